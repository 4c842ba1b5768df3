"""Where the model departs from the measurements: residual cells, the gap, and significant regions.

A *cell* is one compared quantity of one view: a peak force of the force–velocity
view (per test, direction and velocity) or a PSD level of the spectrum view (per
test and read-out frequency). Its residual r = measured − predicted is normalised
by the repeatability, z = r/σ (σ: the point's measured spread, else the declared
``repeatability``), so |z| = 1 is the noise floor.

The gap of a set of cells is G = √(mean z²): 1 when the model is as good as the
measurement repeats, larger when it is not.

A cell is *flagged* when it is significant both statistically and practically:
its two-sided p-value (z standard normal) survives the Benjamini–Hochberg
correction at q = 0.05 over all cells, and |r| exceeds the practical floor (2 %
of the force, or 2 dB, the paper's tolerances). Flagged cells of one view and
direction that are neighbours on the velocity or frequency axis form a region;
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
UNITS = {"force_velocity": "m/s", "psd": "Hz"}


@dataclass(frozen=True)
class Cell:
    """One compared quantity.

    Attributes
    ----------
    view:
        ``"force_velocity"`` or ``"psd"``.
    test:
        The measured test's file.
    direction:
        ``"rebound"`` or ``"compression"``; ``None`` for a spectrum.
    coordinate:
        The peak velocity [m/s] or the frequency [Hz].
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
        The coordinate range [m/s or Hz].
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

    @property
    def where(self) -> str:
        """In words: ``compression 1.05–1.57 m/s``."""
        span = f"{self.low:g}" if self.low == self.high else f"{self.low:g}–{self.high:g}"
        side = f"{self.direction} " if self.direction else ""
        return f"{side}{span} {UNITS.get(self.view, '')}".strip()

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
        groups.setdefault((cell.view, cell.direction), []).append(index)
    for (view, direction), members in groups.items():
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
