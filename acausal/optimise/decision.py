"""The decision: the front ranked, the ranking's stability, the best designs decoded like the paper's Table 8.

A study may say how to rank its front::

    decision:
      exponent: 3                                   # p
      weights: {eps_DF: 1000, eps_PSD: 1, eps_S: 1} # inside the sum
      reference: ideal          # or zero, or: design ../../catalogs/paper_case2.yaml
      top: 10                   # designs followed by the stability report

The defaults are the paper's (:mod:`acausal.optimise.ranking`). ``reference:
design FILE`` takes ``F0`` from a validated design of the study's design space,
evaluated through the store like any design. The front is ranked as it stands
and again after normalising each objective to the front's ideal–nadir range;
the stability report says how the top designs move when each weight and ``p``
are doubled and halved. The decision never changes an evaluation, so it is not
part of the settings hash: re-deciding reuses every stored design.

Written to the output folder: ``decision.json`` (everything, for programs) and
``decision.md`` (the best designs decoded, for people).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from acausal.errors import SchemaError
from acausal.files import write_atomically
from acausal.model.schema import check_keys, expect_mapping, expect_number
from acausal.optimise.ranking import (
    DEFAULT_EXPONENT,
    column_weights,
    rank_front,
    reference_point,
    stability_report,
)
from acausal.optimise.store import Evaluation

__all__ = ["Decision", "decide", "parse_decision", "write_decision"]

DECISION_KEYS = ("exponent", "weights", "reference", "top")
#: Designs decoded in ``decision.md``, as many as the paper's Table 8 compares.
TABLE_DESIGNS = 5


@dataclass(frozen=True)
class Decision:
    """How a study's front is ranked.

    Attributes
    ----------
    exponent:
        ``p`` of the Minkowski distance.
    weights:
        ``{objective: weight}``; ``None`` for the paper's defaults.
    reference:
        ``"ideal"``, ``"zero"`` or ``"design"``.
    reference_codes:
        The reference design's codes when ``reference == "design"``.
    reference_file:
        That design's file, as written in the study.
    top:
        How many of the best designs the stability report follows.
    """

    exponent: float = DEFAULT_EXPONENT
    weights: dict[str, float] | None = None
    reference: str = "ideal"
    reference_codes: tuple[int, ...] | None = None
    reference_file: str | None = None
    top: int = 10


def parse_decision(data, objectives: Sequence[str], design_codes) -> Decision:
    """Read a study's ``decision:`` mapping (``None``: the defaults).

    Parameters
    ----------
    data:
        The located mapping, or ``None``.
    objectives:
        The study's objective names (the weights must name them).
    design_codes:
        ``(file name, location) -> codes``: reads a design file of the study's space.

    Raises
    ------
    SchemaError
        For an unknown key, a non-positive exponent or weight, a weight on no
        objective, an unknown reference, or a bad design file; each located.
    """
    if data is None:
        return Decision()
    check_keys(data, DECISION_KEYS, "decision")
    exponent = DEFAULT_EXPONENT
    if "exponent" in data:
        exponent = expect_number(
            data["exponent"], "decision.exponent", data.location_of("exponent")
        )
        if not (math.isfinite(exponent) and exponent > 0):
            raise SchemaError(
                f"decision.exponent {exponent:g} must be positive", data.location_of("exponent")
            )
    weights = None
    if "weights" in data:
        raw = expect_mapping(data["weights"], "decision.weights", data.location_of("weights"))
        weights = {}
        for name, value in raw.items():
            where = raw.location_of(name)
            if name not in objectives:
                raise SchemaError(
                    f"decision.weights names '{name}', which is not an objective of the study",
                    where,
                    hint=f"the objectives are {', '.join(objectives)}",
                )
            weight = expect_number(value, f"decision.weights.{name}", where)
            if not (math.isfinite(weight) and weight >= 0):
                raise SchemaError(f"decision.weights.{name} {weight:g} must be ≥ 0", where)
            weights[str(name)] = float(weight)
    top = 10
    if "top" in data:
        top = expect_number(data["top"], "decision.top", data.location_of("top"))
        if top != int(top) or top < 1:
            raise SchemaError(
                "decision.top must be a whole number of at least 1", data.location_of("top")
            )
    reference = str(data.get("reference", "ideal")).strip()
    if reference in ("ideal", "zero"):
        return Decision(exponent, weights, reference, top=int(top))
    word, _, file_name = reference.partition(" ")
    if word != "design" or not file_name.strip():
        raise SchemaError(
            f"decision.reference '{reference}' is not ideal, zero or 'design FILE'",
            data.location_of("reference"),
            hint="e.g. reference: design ../../catalogs/paper_case2.yaml",
        )
    file_name = file_name.strip()
    codes = design_codes(file_name, data.location_of("reference"))
    return Decision(exponent, weights, "design", codes, file_name, int(top))


def decide(study, front: Sequence[Evaluation], reference: Evaluation | None = None) -> dict:
    """The decision report of ``front`` (a study's non-dominated successful evaluations).

    Parameters
    ----------
    study:
        The study (its objectives, variables, design space and :class:`Decision`).
    front:
        The front.
    reference:
        The evaluation of ``study.decision.reference_codes`` when the reference is a design.

    Returns
    -------
    dict
        JSON-ready: the settings, ``F0``, ``ranking`` (every front design best first,
        with its codes, catalogue values, objectives, distance and rank, raw and
        normalised) and ``stability`` (raw and normalised rows of
        :func:`~acausal.optimise.ranking.stability_report`).
    """
    decision = study.decision
    names = list(study.objectives)
    matrix = np.array([[e.objectives[name] for name in names] for e in front], dtype=float)
    point = decision.reference
    if decision.reference == "design":
        if reference is None or reference.status != "ok":
            message = "not evaluated" if reference is None else reference.message
            raise SchemaError(
                f"the decision's reference design {decision.reference_file} has no objectives "
                f"({message})",
                hint="give a reference design that simulates",
            )
        point = [reference.objectives[name] for name in names]
    options = {"weights": decision.weights, "exponent": decision.exponent, "reference": point}
    raw = rank_front(matrix, names, **options)
    normalised = rank_front(matrix, names, **options, normalised=True)
    order = np.argsort(raw["rank"], kind="stable")
    ranking = [
        {
            "rank": int(raw["rank"][i]),
            "rank_normalised": int(normalised["rank"][i]),
            "distance": float(raw["distance"][i]),
            "distance_normalised": float(normalised["distance"][i]),
            "codes": dict(zip(study.variables, front[i].codes, strict=True)),
            "values": {name: front[i].values[name] for name in study.variables},
            "objectives": {name: front[i].objectives[name] for name in names},
        }
        for i in order
    ]
    top = min(decision.top, len(front))
    return {
        "objectives": names,
        "exponent": decision.exponent,
        "weights": dict(zip(names, column_weights(names, decision.weights).tolist(), strict=True)),
        "reference": decision.reference
        if decision.reference != "design"
        else f"design {decision.reference_file}",
        "reference_point": dict(zip(names, reference_point(matrix, point).tolist(), strict=True)),
        "front_size": len(front),
        "top": top,
        "ranking": ranking,
        "stability": {
            kind: stability_report(
                matrix, names, **options, normalised=kind == "normalised", top=top
            )
            for kind in ("raw", "normalised")
        },
    }


def write_decision(study, report: dict, out) -> list[Path]:
    """Write ``decision.json`` and ``decision.md`` to ``out``; the paths written."""
    out = Path(out)
    paths = [out / "decision.json", out / "decision.md"]
    write_atomically(paths[0], json.dumps(report, indent=2, allow_nan=True) + "\n")
    write_atomically(paths[1], decision_table(study, report))
    return paths


def decision_table(study, report: dict) -> str:
    """The best designs decoded into catalogue values, one column each (like the paper's Table 8)."""
    best = report["ranking"][:TABLE_DESIGNS]
    weights = ", ".join(f"{name} {w:g}" for name, w in report["weights"].items())
    lines = [
        f"# {study.name}: the best designs of a front of {report['front_size']}",
        "",
        f"Ranked by the weighted Minkowski distance to the {report['reference']} point, "
        f"p = {report['exponent']:g}, weights {weights} (inside the sum).",
        "",
        "| variable | " + " | ".join(f"rank {row['rank']}" for row in best) + " |",
        "|---|" + "---:|" * len(best),
    ]
    for name in study.variables:
        variable = study.space.variables[name]
        label = f"{name} {variable.description}".strip()
        unit = "" if variable.unit in ("-", "entry") else f" {variable.unit}"
        cells = [f"{_written(row['values'][name])}{unit} (#{row['codes'][name]})" for row in best]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    for name in report["objectives"]:
        cells = [f"{row['objectives'][name]:.3g} %" for row in best]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines.append("| distance | " + " | ".join(f"{row['distance']:.4g}" for row in best) + " |")
    lines.append(
        "| rank, normalised objectives | "
        + " | ".join(str(row["rank_normalised"]) for row in best)
        + " |"
    )
    lines += ["", f"How the top {report['top']} move when one setting changes:", ""]
    lines += ["| change | top shared (raw) | largest rank shift (raw) | top shared (normalised) |"]
    lines += ["|---|---:|---:|---:|"]
    for raw, normalised in zip(
        report["stability"]["raw"], report["stability"]["normalised"], strict=True
    ):
        lines.append(
            f"| {raw['change']} | {raw['top_overlap']}/{report['top']} | "
            f"{raw['max_rank_shift']} | {normalised['top_overlap']}/{report['top']} |"
        )
    return "\n".join(lines) + "\n"


def _written(value) -> str:
    """A catalogue value as a person writes it: 5, not 5.0; an entry name as it is."""
    return f"{value:g}" if isinstance(value, float) else str(value)
