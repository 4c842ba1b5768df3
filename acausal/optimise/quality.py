"""How good a search is: replaying it on an enumerated design space and measuring hypervolume.

A design space small enough to enumerate (every design simulated once and
kept as a table) gives the true front. A search then runs exactly as a study
does, through the same batch evaluator, store and budget, but its designs are
looked up in the table instead of simulated, so it measures the search and
not the model, in seconds. Its quality is the hypervolume of the front it
found relative to the true front's.

The hypervolume is taken in objectives normalised to the true front's
ideal–nadir range (ideal → 0, nadir → 1), with the fixed reference point 1.1
in every objective (:data:`REFERENCE_POINT`): scale-free, and the same point
for every search compared. Points beyond it add nothing.

Table format (CSV, ``#`` lines first)::

    # model_hash: ...
    # settings_hash: ...
    x1,x2,x3,x4,eps_DF,eps_PSD,eps_S,status
    1,1,1,1,12.5,-3.1,40.2,ok
"""

from __future__ import annotations

import csv
import os
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np
from pymoo.indicators.hv import HV

from acausal.errors import InputDataError
from acausal.optimise.evaluator import EvaluatorSpec
from acausal.optimise.ranking import non_dominated
from acausal.optimise.runner import GenerationEvaluator, search
from acausal.optimise.store import Evaluation, EvaluationStore

__all__ = [
    "REFERENCE_POINT",
    "EnumeratedSpace",
    "front_of",
    "objectives_of",
    "random_search",
    "relative_hypervolume",
    "replay_search",
]

#: The hypervolume's reference point in normalised objectives.
REFERENCE_POINT = 1.1


class EnumeratedSpace:
    """Every design of a space with its objectives (``None`` for a failed design), read from a table.

    Parameters
    ----------
    path:
        The CSV table.
    variables, objectives:
        The column names expected.

    Raises
    ------
    InputDataError
        For a missing or malformed table, naming the file and row.
    """

    def __init__(
        self, path: str | os.PathLike, variables: Sequence[str], objectives: Sequence[str]
    ):
        self.path = Path(path)
        self.variables, self.objectives = list(variables), list(objectives)
        self.header: dict[str, str] = {}
        self.designs: dict[tuple[int, ...], np.ndarray | None] = {}
        try:
            lines = self.path.read_text().splitlines()
        except OSError as error:
            raise InputDataError(
                f"cannot read the enumerated table {self.path}: {error.strerror}",
                hint="run `python bench/search_quality.py enumerate` to make it",
            ) from None
        while lines and lines[0].startswith("#"):
            key, _, value = lines.pop(0)[1:].partition(":")
            self.header[key.strip()] = value.strip()
        rows = csv.DictReader(lines)
        expected = [*self.variables, *self.objectives, "status"]
        if rows.fieldnames != expected:
            raise InputDataError(
                f"{self.path}: the columns are {rows.fieldnames}, not {expected}",
                hint="regenerate the table with bench/search_quality.py",
            )
        for number, row in enumerate(rows, start=len(self.header) + 2):
            try:
                codes = tuple(int(row[name]) for name in self.variables)
                ok = row["status"] == "ok"
                values = np.array([float(row[name]) for name in self.objectives]) if ok else None
            except (TypeError, ValueError):
                raise InputDataError(
                    f"{self.path}:{number}: a code or objective is not a number",
                    hint="regenerate the table with bench/search_quality.py",
                ) from None
            self.designs[codes] = values
        succeeded = [v for v in self.designs.values() if v is not None]
        if not succeeded:
            raise InputDataError(f"{self.path}: no design succeeded", hint="regenerate the table")
        matrix = np.array(succeeded)
        self.front = matrix[non_dominated(matrix)]
        self.ideal, self.nadir = self.front.min(axis=0), self.front.max(axis=0)

    def hypervolume(self, objectives) -> float:
        """The hypervolume of ``objectives`` (n × m, raw), normalised to the true front's range."""
        points = np.asarray(objectives, dtype=float).reshape(-1, len(self.objectives))
        span = np.where(self.nadir > self.ideal, self.nadir - self.ideal, 1.0)
        indicator = HV(ref_point=np.full(len(self.objectives), REFERENCE_POINT))
        return float(indicator((points - self.ideal) / span)) if len(points) else 0.0

    def simulate(self, spec):
        """``simulate(designs)`` of the study's batch evaluator, by look-up in the table."""

        def simulate(designs) -> list[Evaluation]:
            evaluations = []
            for codes in designs:
                if tuple(codes) not in self.designs:
                    raise InputDataError(f"{self.path} holds no design {list(codes)}")
                values = self.designs[tuple(codes)]
                evaluations.append(
                    Evaluation(
                        spec.model_hash,
                        spec.settings_hash,
                        tuple(codes),
                        spec.study.written_values(codes),
                        {},
                        {}
                        if values is None
                        else dict(zip(self.objectives, values.tolist(), strict=True)),
                        "ok" if values is not None else "failed",
                        None if values is not None else "failed when the table was enumerated",
                    )
                )
            return evaluations

        return simulate


def relative_hypervolume(space: EnumeratedSpace, objectives) -> float:
    """The hypervolume of ``objectives`` as a fraction of the true front's."""
    return space.hypervolume(objectives) / space.hypervolume(space.front)


def replay_search(
    study,
    space: EnumeratedSpace,
    folder,
    seed: int,
    algorithm: str | None = None,
    budget: int | None = None,
) -> list[Evaluation]:
    """Run ``study``'s search on the table: the study's evaluations in the order they were made.

    Parameters
    ----------
    study:
        The study (its variables must be the table's).
    space:
        The enumerated table.
    folder:
        Where the run's store and checkpoint go.
    seed, algorithm, budget:
        Override the study's.
    """
    study = replace(study, seed=seed, algorithm=algorithm or study.algorithm)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    spec = EvaluatorSpec(study, space.header.get("model_hash", "table"), study.settings_hash())
    study_id = f"{study.name}/{study.algorithm}/{seed}"
    with EvaluationStore(folder / "evaluations.sqlite") as store:
        generation = GenerationEvaluator(
            study, store, study_id, spec, space.simulate(spec), budget or study.budget
        )
        if study.reference_codes is not None:  # as a study run does first
            generation.evaluations([study.reference_codes])
        search(generation, folder / "checkpoint.json")
        # The store's row ids are the order of recording.
        return sorted(store.evaluations(study_id), key=lambda e: e.id)


def random_search(space: EnumeratedSpace, budget: int, seed: int) -> list[np.ndarray | None]:
    """``budget`` distinct designs drawn uniformly from the table: their objectives, in draw order."""
    designs = list(space.designs)
    chosen = np.random.default_rng(seed).choice(len(designs), size=budget, replace=False)
    return [space.designs[designs[i]] for i in chosen]


def front_of(objectives) -> np.ndarray:
    """The non-dominated rows of the successful designs' objectives (``None`` rows dropped)."""
    matrix = np.array([row for row in objectives if row is not None], dtype=float)
    return matrix[non_dominated(matrix)] if len(matrix) else matrix


def objectives_of(
    evaluations: Sequence[Evaluation], names: Sequence[str]
) -> list[np.ndarray | None]:
    """Each evaluation's objective vector in ``names`` order, ``None`` for a failed one."""
    return [
        np.array([e.objectives[name] for name in names]) if e.status == "ok" else None
        for e in evaluations
    ]
