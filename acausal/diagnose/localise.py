"""Where the model departs from the measurements: residual cells, the gap, and significant regions.

A *cell* is one compared quantity of one view: a peak force of the force–velocity
view (per test, direction and velocity), a PSD level of the spectrum view (per
test and read-out frequency), a loop's shape in one stroke-phase sector (its
mean force over the RMS of the loop's sector means, per sine test, at the
sector's middle phase: 0° full extension, 180° full compression), or a peak
force of one cycle of a sine record (the cycle-index view). Its residual
r = measured − predicted is normalised by the repeatability, z = r/σ (σ: the
point's measured spread, else the declared ``repeatability``), so |z| = 1 is
the noise floor.

The gap of a set of cells is G = √(mean z²): 1 when the model is as good as the
measurement repeats, larger when it is not.

A cell is *flagged* when it is significant both statistically and practically:
its two-sided p-value (z standard normal) survives the Benjamini–Hochberg
correction at q = 0.05 over all cells, and |r| exceeds the practical floor (2 %
of the force or of a loop's RMS, or 2 dB, the paper's tolerances). Flagged
cells of one view and direction that are neighbours on the velocity,
frequency, phase or cycle axis form a region (the loop and cycle-index views:
within one test condition);
a region's share is its part of the excess Σ max(z² − 1, 0) over all cells, the
part of the gap above the noise floor it holds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import false_discovery_control, norm

__all__ = ["Cell", "Region", "fixed_regions", "flagged", "gap", "localise"]

FALSE_DISCOVERY_RATE = 0.05
FORCE_FLOOR = 0.02  # of the measured force
PSD_FLOOR_DB = 2.0
UNITS = {"force_velocity": "m/s", "psd": "Hz", "loop": "°", "cycle_index": "cycle"}
# Views whose axis lives within one test condition (a loop's phase, a record's cycles).
WITHIN_CONDITION = ("loop", "cycle_index")


@dataclass(frozen=True)
class Cell:
    """One compared quantity.

    Attributes
    ----------
    view:
        ``"force_velocity"``, ``"psd"``, ``"loop"`` or ``"cycle_index"``.
    test:
        The measured test's file.
    direction:
        ``"rebound"`` or ``"compression"``; ``None`` for a spectrum.
    coordinate:
        The peak velocity [m/s], the frequency [Hz], the sector's phase [°] or the
        cycle's number.
    measured, predicted:
        The values [N or dB].
    sigma:
        The repeatability [N or dB].
    floor:
        The practical floor |r| must exceed to be flagged [N or dB].
    condition:
        The test condition the cell belongs to, for splits by condition
        (a force point's velocity and stroke, a spectrum's test).
    """

    view: str
    test: str
    direction: str | None
    coordinate: float
    measured: float
    predicted: float
    sigma: float
    floor: float
    condition: str

    @property
    def residual(self) -> float:
        """measured − predicted."""
        return self.measured - self.predicted

    @property
    def z(self) -> float:
        """The residual over the repeatability."""
        return self.residual / self.sigma


@dataclass(frozen=True)
class Region:
    """Neighbouring flagged cells of one view and direction.

    Attributes
    ----------
    view, direction:
        As the cells'.
    low, high:
        The coordinate range [m/s, Hz, ° or cycle].
    cells:
        How many cells it holds.
    share:
        Its part of the excess gap of all cells, 0–1.
    mean_z:
        The mean normalised residual (its sign: measured above the model is +).
    """

    view: str
    direction: str | None
    low: float
    high: float
    cells: int
    share: float
    mean_z: float
    condition: str | None = None  # the loop's or record's test condition

    @property
    def where(self) -> str:
        """In words: ``compression 1.05–1.57 m/s``, ``rebound 337.5 ° of fv.csv@0.52``."""
        span = f"{self.low:g}" if self.low == self.high else f"{self.low:g}–{self.high:g}"
        side = f"{self.direction} " if self.direction else ""
        of = f" of {self.condition}" if self.condition else ""
        return f"{side}{span} {UNITS.get(self.view, '')}".strip() + of

    def as_dict(self) -> dict:
        return {
            "view": self.view,
            "where": self.where,
            "share": self.share,
            "cells": self.cells,
            "mean_z": self.mean_z,
            "measured_above_model": self.mean_z > 0,
        }


def gap(cells: Sequence[Cell]) -> float:
    """√(mean z²) over ``cells``; NaN for none."""
    if not cells:
        return float("nan")
    return float(np.sqrt(np.mean([cell.z**2 for cell in cells])))


def flagged(cells: Sequence[Cell], rate: float = FALSE_DISCOVERY_RATE) -> np.ndarray:
    """Which cells are significant statistically (Benjamini–Hochberg at ``rate``) and practically."""
    z = np.array([cell.z for cell in cells])
    if not len(z):
        return np.zeros(0, dtype=bool)
    adjusted = false_discovery_control(2.0 * norm.sf(np.abs(z)), method="bh")
    practical = np.array([abs(cell.residual) > cell.floor for cell in cells])
    return (adjusted <= rate) & practical


def localise(cells: Sequence[Cell], rate: float = FALSE_DISCOVERY_RATE, marks=None) -> list[Region]:
    """The significant regions of ``cells`` (or those of ``marks``), the largest share first."""
    cells = list(cells)
    marks = flagged(cells, rate) if marks is None else marks
    excess = np.array([max(cell.z**2 - 1.0, 0.0) for cell in cells])
    total = float(excess.sum())
    regions = []
    groups: dict[tuple, list[int]] = {}
    for index, cell in enumerate(cells):
        condition = cell.condition if cell.view in WITHIN_CONDITION else None
        groups.setdefault((cell.view, cell.direction, condition), []).append(index)
    for (view, direction, condition), members in groups.items():
        # Neighbours on the axis: sorted by coordinate, a run of flagged cells.
        members.sort(key=lambda i: cells[i].coordinate)
        run: list[int] = []
        for index in [*members, None]:
            if index is not None and marks[index]:
                run.append(index)
                continue
            if run:
                share = float(excess[run].sum() / total) if total > 0 else 0.0
                regions.append(
                    Region(
                        view,
                        direction,
                        cells[run[0]].coordinate,
                        cells[run[-1]].coordinate,
                        len(run),
                        share,
                        float(np.mean([cells[i].z for i in run])),
                        condition,
                    )
                )
                run = []
    return sorted(regions, key=lambda region: -region.share)


def fixed_regions(before: Sequence[Cell], after: Sequence[Cell]) -> list[Region]:
    """The regions of ``before`` whose cells are flagged there and no longer in ``after``.

    ``before`` and ``after`` are the same cells (same order) under two hypotheses;
    shares are of ``before``'s excess.
    """
    return localise(before, marks=flagged(before) & ~flagged(after))
