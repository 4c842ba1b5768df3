"""A study's front and its outputs: the CSV tables, the decision and the figures.

The front is the non-dominated set of ALL the study's successful evaluations
(every run, cache hits included), not the last population. It is ranked as the
study's ``decision:`` says (:mod:`acausal.optimise.decision`; by default the
paper's p = 3, w = 1000, 1, 1 on eps_DF, eps_PSD, eps_S, F0 the front's ideal
point); ``pareto.csv``'s ``rank`` is that ranking.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from itertools import combinations
from pathlib import Path

import numpy as np

from acausal.files import write_atomically
from acausal.optimise.decision import decide, write_decision
from acausal.optimise.figures import plot_parallel_coordinates, plot_top_designs
from acausal.optimise.ranking import non_dominated
from acausal.optimise.store import Evaluation, EvaluationStore
from acausal.optimise.study import Study
from acausal.simulate.plot import pyplot, save_figure

__all__ = ["pareto_columns", "study_front", "write_outputs"]

#: The best designs drawn against the reference in the top-design figures.
TOP_DRAWN = 5


def study_front(evaluations: Sequence[Evaluation], names: Sequence[str]) -> list[Evaluation]:
    """The non-dominated evaluations among the successful ones, in the order given."""
    succeeded = [e for e in evaluations if e.status == "ok"]
    if not succeeded:
        return []
    return [succeeded[i] for i in non_dominated(_objectives(succeeded, names))]


def pareto_columns(study: Study) -> list[str]:
    """``pareto.csv``'s header: codes, ``value_<variable>``, objectives, ``rank``."""
    variables = study.variables
    return [*variables, *(f"value_{name}" for name in variables), *study.objectives, "rank"]


def write_outputs(study: Study, store: EvaluationStore, study_id: str, out) -> list[Path]:
    """Write the study's outputs to ``out``; the files written.

    Always ``pareto.csv`` and ``evaluations.csv``; with a front also
    ``pareto.png``, ``parallel_coordinates.png``, ``decision.json``,
    ``decision.md`` and the top designs' figures of the procedures run
    (``top_force_velocity.png``, ``top_psd.png``, ``top_stress.png``).
    """
    out = Path(out)
    evaluations = store.evaluations(study_id)
    by_codes = {e.codes: e for e in evaluations}
    front = study_front(evaluations, study.objectives)
    report = decide(study, front, by_codes.get(study.decision.reference_codes)) if front else None
    ranks = np.zeros(len(front), dtype=int)
    position = {e.codes: index for index, e in enumerate(front)}
    for row in report["ranking"] if report else ():
        ranks[position[tuple(row["codes"].values())]] = row["rank"]
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(pareto_columns(study))
    for index in np.argsort(ranks, kind="stable"):
        evaluation = front[index]
        writer.writerow(
            [
                *evaluation.codes,
                *(evaluation.values[name] for name in study.variables),
                *(evaluation.objectives[name] for name in study.objectives),
                int(ranks[index]),
            ]
        )
    written = [out / "pareto.csv", out / "evaluations.csv"]
    write_atomically(written[0], text.getvalue())
    store.export_csv(study_id, written[1], study.variables, study.objectives)
    if not front:
        return written
    plot_front(evaluations, front, ranks, study.objectives, out / "pareto.png", study.name)
    plot_parallel_coordinates(study, front, ranks, out / "parallel_coordinates.png")
    written += [out / "pareto.png", out / "parallel_coordinates.png"]
    written += write_decision(study, report, out)
    best = [front[position[tuple(row["codes"].values())]] for row in report["ranking"][:TOP_DRAWN]]
    written += plot_top_designs(
        study,
        best,
        by_codes.get(study.reference_codes),
        study.objective_data.get("band"),
        out,
    )
    return written


def plot_front(evaluations, front, ranks, names: Sequence[str], path, title: str = "") -> None:
    """The 3-D front (first three objectives) and every pairwise projection, coloured by rank.

    Dominated successful evaluations are drawn in grey behind the front.
    """
    plt = pyplot()
    succeeded = [e for e in evaluations if e.status == "ok"]
    everything = _objectives(succeeded, names)
    points = _objectives(front, names)
    pairs = list(combinations(range(len(names)), 2))
    panels = len(pairs) + (len(names) >= 3)
    columns = min(panels, 2)
    rows = -(-panels // columns)
    figure = plt.figure(figsize=(5.5 * columns, 4.5 * rows))
    colour = {"c": ranks, "cmap": "viridis_r", "s": 24, "edgecolors": "k", "linewidths": 0.3}
    panel = 1
    if len(names) >= 3:
        axis = figure.add_subplot(rows, columns, panel, projection="3d")
        axis.scatter(points[:, 0], points[:, 1], points[:, 2], **colour)
        axis.set_xlabel(names[0])
        axis.set_ylabel(names[1])
        axis.set_zlabel(names[2])
        axis.set_title("front")
        panel += 1
    for i, j in pairs:
        axis = figure.add_subplot(rows, columns, panel)
        axis.scatter(everything[:, i], everything[:, j], s=8, color="0.8", label="evaluated")
        scatter = axis.scatter(points[:, i], points[:, j], label="front", **colour)
        axis.set_xlabel(names[i])
        axis.set_ylabel(names[j])
        axis.grid(True, alpha=0.3)
        axis.legend(fontsize="small")
        panel += 1
    # One colour bar, beside the last projection: the ranks are the same in every panel.
    figure.colorbar(scatter, ax=axis, label="rank (1 = closest to the ideal point)")
    if title:
        figure.suptitle(title)
    save_figure(figure, path)


def _objectives(evaluations: Sequence[Evaluation], names: Sequence[str]) -> np.ndarray:
    return np.array([[e.objectives[name] for name in names] for e in evaluations], dtype=float)
