"""A study's figures besides ``pareto.png``: the front in parallel coordinates and the top designs.

:func:`plot_parallel_coordinates` draws every front design as one polyline
across the objectives and the design variables, coloured by rank.
:func:`plot_top_designs` draws the best few designs' raw procedure results
against the reference design's (the paper's Figures 9–12): the force–velocity
curves within the target band, the rod acceleration PSD and the shim stress.

Forces are magnitudes [N] and stresses [MPa] as the procedures report them and
as :mod:`acausal.procedures.plots` draws them.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from acausal.optimise.store import Evaluation
from acausal.optimise.study import Study
from acausal.procedures.force_velocity import DIRECTIONS
from acausal.procedures.plots import draw_band, finish_axis
from acausal.simulate.plot import pyplot, save_figure

__all__ = ["TOP_DESIGN_FIGURES", "plot_parallel_coordinates", "plot_top_designs"]

#: The file each procedure's top-design figure is written to, in the order written.
TOP_DESIGN_FIGURES = {
    "fv": "top_force_velocity.png",
    "nvh": "top_psd.png",
    "stress": "top_stress.png",
}
#: How many of the best designs are drawn thick, on top of the rest.
HIGHLIGHTED = 10
#: Markers telling the directions apart; the colour tells the designs apart.
DIRECTION_MARKERS = {"rebound": "o", "compression": "s"}


def plot_parallel_coordinates(study: Study, front: Sequence[Evaluation], ranks, path) -> None:
    """The front in parallel coordinates: one axis per objective, then one per design variable.

    Each axis runs from 0 to 1 over its own range: an objective over the
    front's minimum to maximum, a variable over its codes 1 to the number of
    its values (so a catalogue of named entries is an axis like any other).
    Both ends are labelled in real units: the objective in per cent, the
    variable's first and last value as the design space writes them. A
    constant axis puts every design at mid-height.

    Parameters
    ----------
    study:
        The study: its objectives, variables and design space.
    front:
        The front's evaluations.
    ranks:
        Their ranks, 1 the best, aligned with ``front``; the polylines are
        coloured by rank and the ten best drawn thick on top.
    path:
        The PNG file to write.

    Raises
    ------
    ValueError
        If the front is empty or ``ranks`` is not one per design.
    """
    ranks = np.asarray(ranks, dtype=int)
    if not front:
        raise ValueError("the front is empty: there is nothing to draw")
    if ranks.shape != (len(front),):
        raise ValueError(f"{ranks.size} ranks for a front of {len(front)} designs")
    # deferred: matplotlib loads only when a figure is drawn (simulate.plot.pyplot)
    from matplotlib.collections import LineCollection

    # deferred: as above
    from matplotlib.colors import Normalize

    objectives = np.array(
        [[e.objectives[name] for name in study.objectives] for e in front], dtype=float
    )
    codes = np.array([e.codes for e in front], dtype=float)
    lowest, highest = objectives.min(axis=0), objectives.max(axis=0)
    heights = np.hstack(
        [
            _scaled(objectives, lowest, highest),
            _scaled(codes - 1.0, 0.0, np.array(study.levels) - 1.0),
        ]
    )
    labels = [(f"{low:.3g} %", f"{high:.3g} %") for low, high in zip(lowest, highest, strict=True)]
    for variable in (study.space.variables[name] for name in study.variables):
        labels.append(
            (
                _written(variable.values[0], variable.unit),
                _written(variable.values[-1], variable.unit),
            )
        )
    names = [*study.objectives, *study.variables]
    positions = np.arange(len(names), dtype=float)

    figure, axis = pyplot().subplots(figsize=(max(8.0, 0.85 * len(names) + 2.0), 5.0))
    # Grey behind the objectives: they are scaled over the front, the variables over the catalogue.
    axis.axvspan(-0.5, len(study.objectives) - 0.5, color="0.93", zorder=0)
    axis.vlines(positions, 0.0, 1.0, colors="k", linewidth=0.8, zorder=4)
    for position, (low, high) in zip(positions, labels, strict=True):
        axis.text(position, -0.03, low, ha="center", va="top", fontsize="x-small")
        axis.text(position, 1.03, high, ha="center", va="bottom", fontsize="x-small")
    # A single rank would make a colour scale of zero width.
    norm = Normalize(vmin=ranks.min(), vmax=max(ranks.max(), ranks.min() + 1))
    order = np.argsort(ranks, kind="stable")
    best, rest = order[:HIGHLIGHTED], order[HIGHLIGHTED:]
    lines = np.stack([np.broadcast_to(positions, heights.shape), heights], axis=-1)
    # Worst first, so the better designs are drawn over the worse ones.
    for chosen, width, alpha, layer in ((rest, 0.7, 0.5, 2), (best, 2.2, 1.0, 3)):
        chosen = chosen[::-1]
        collection = LineCollection(
            lines[chosen], cmap="viridis_r", norm=norm, linewidths=width, alpha=alpha, zorder=layer
        )
        collection.set_array(ranks[chosen])
        axis.add_collection(collection)
    figure.colorbar(collection, ax=axis, label="rank (1 = closest to the ideal point)")
    axis.set_xticks(positions, names)
    axis.set_xlim(-0.5, len(names) - 0.5)
    axis.set_ylim(-0.15, 1.15)
    axis.set_yticks([])
    for side in ("left", "right", "top"):
        axis.spines[side].set_visible(False)
    axis.set_title(f"{study.name}: the front ({len(front)} designs) in parallel coordinates")
    save_figure(figure, path)


def plot_top_designs(
    study: Study,
    top: Sequence[Evaluation],
    reference: Evaluation | None,
    band,
    out,
) -> list[Path]:
    """The best designs' procedure results against the reference's: one figure per procedure.

    ``top_force_velocity.png`` (fv): rebound and compression force [N] against
    target velocity [m/s], within the target band. ``top_psd.png`` (nvh): the
    rod acceleration PSD [dB] against frequency [Hz]. ``top_stress.png``
    (stress): the peak bending stress [MPa] of each shim stack against
    velocity [m/s]. Each design is one colour, named in the legend by its rank
    and codes; the reference is dashed black; the direction is the marker.
    A procedure that no top design has results of gets no figure.

    Parameters
    ----------
    study:
        The study (its name titles the figures).
    top:
        The best designs' evaluations, best first.
    reference:
        The reference design's evaluation, or ``None``.
    band:
        A :class:`acausal.objectives.band.ForceVelocityBand` shaded on the
        force–velocity figure, or ``None``.
    out:
        The folder to write to.

    Returns
    -------
    list of Path
        The figures written, in the order of :data:`TOP_DESIGN_FIGURES`.
    """
    out = Path(out)
    written = []
    for procedure, file_name in TOP_DESIGN_FIGURES.items():
        if not any(procedure in evaluation.results for evaluation in top):
            continue
        figure, axis = pyplot().subplots(figsize=(7.5, 5.0))
        curves = _curves(top, reference, procedure)
        path = out / file_name
        if procedure == "fv":
            # Grey: the colours tell the designs apart.
            for direction in DIRECTIONS:
                draw_band(axis, band, direction, "0.5", nominal_colour="0.4")
            _draw_directions(axis, curves, "")
            finish_axis(
                figure,
                axis,
                path,
                "peak velocity [m/s]",
                "force [N]",
                _title(study, "force–velocity"),
            )
        elif procedure == "nvh":
            for label, style, table in curves:
                axis.plot(table["frequency"], table["psd_dB"], linewidth=1.2, label=label, **style)
            finish_axis(
                figure,
                axis,
                path,
                "frequency [Hz]",
                "PSD [dB re 1 (m/s²)²/Hz]",
                _title(study, "rod acceleration PSD"),
            )
        else:
            _draw_directions(axis, curves, "_MPa")
            finish_axis(
                figure,
                axis,
                path,
                "peak velocity [m/s]",
                "peak bending stress [MPa]",
                _title(study, "shim stress"),
            )
        written.append(path)
    return written


def _curves(top, reference, procedure: str) -> list[tuple[str, dict, dict]]:
    """``(legend label, line style, results table)`` of each design with results of ``procedure``."""
    curves = [
        (f"rank {number}: {_codes(e.codes)}", {"color": f"C{(number - 1) % 10}"}, e)
        for number, e in enumerate(top, start=1)
    ]
    if reference is not None:
        style = {"color": "k", "linestyle": "--"}
        curves.append((f"reference: {_codes(reference.codes)}", style, reference))
    return [
        (label, style, e.results[procedure]) for label, style, e in curves if procedure in e.results
    ]


def _scaled(values: np.ndarray, lowest, highest) -> np.ndarray:
    """``values`` mapped column by column from [lowest, highest] to [0, 1]; 0.5 where constant."""
    span = np.broadcast_to(np.asarray(highest - lowest, dtype=float), values.shape[1:])
    constant = span <= 0.0
    scaled = (values - lowest) / np.where(constant, 1.0, span)
    return np.where(constant, 0.5, scaled)


def _written(value, unit: str) -> str:
    """A catalogue value as written, with its unit; an entry name or a pure number stands alone."""
    if isinstance(value, str):
        return value
    return f"{value:g}" if unit in ("", "-") else f"{value:g} {unit}"


def _codes(codes: Sequence[int]) -> str:
    return "-".join(str(code) for code in codes)


def _title(study: Study, what: str) -> str:
    return f"{study.name}: {what} of the top designs"


def _draw_directions(axis, curves, suffix: str) -> None:
    """Rebound and compression of each curve; the legend keys the markers once, not per design."""
    for label, style, table in curves:
        for direction, marker in DIRECTION_MARKERS.items():
            axis.plot(
                table["velocity"],
                table[direction + suffix],
                marker=marker,
                markersize=4,
                linewidth=1.2,
                label=label if direction == DIRECTIONS[0] else None,
                **style,
            )
    for direction, marker in DIRECTION_MARKERS.items():
        axis.plot([], [], marker=marker, color="0.3", linestyle="none", label=direction)
