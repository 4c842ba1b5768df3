"""Evaluating designs: one process's evaluator, what a worker process receives, and the worker's entry points.

The study runner (:mod:`acausal.optimise.runner`) evaluates in its own process
or on a pool of worker processes, the cluster module
(:mod:`acausal.optimise.cluster`) on Dask workers; both build a
:class:`DesignEvaluator` from an :class:`EvaluatorSpec` and hand it designs in
:func:`chunks`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

from acausal import load
from acausal.errors import AcausalError
from acausal.objectives import OBJECTIVES, score_design
from acausal.optimise.store import Evaluation
from acausal.optimise.study import Study
from acausal.procedures import PROCEDURES, run_procedure

__all__ = [
    "CHUNKS_PER_WORKER",
    "DesignEvaluator",
    "EvaluatorSpec",
    "chunks",
    "evaluate_chunk_in_worker",
    "plugin_snapshots",
    "start_worker",
]
#: Chunks per worker in a generation: a few, so a worker with quick designs is not idle.
CHUNKS_PER_WORKER = 2
#: The registries whose in-process registrations a worker process must be given.
SHIPPED_REGISTRIES = (PROCEDURES, OBJECTIVES)


@dataclass(frozen=True)
class EvaluatorSpec:
    """What an evaluating process needs, as data it can receive by pickle.

    Attributes
    ----------
    study:
        The study.
    model_hash, settings_hash:
        The store's key parts of every evaluation.
    reference:
        The reference design's procedure results, ``None`` before it is evaluated
        or for a study without one.
    plugins:
        ``{entry-point group: registry snapshot}``: the procedures and objectives
        that this process registered in-process and the study uses
        (:func:`plugin_snapshots`), for worker processes to register too.
    """

    study: Study
    model_hash: str
    settings_hash: str
    reference: dict | None = None
    plugins: dict = field(default_factory=dict)


def plugin_snapshots(study: Study) -> dict:
    """The in-process procedures and objectives ``study`` uses, by entry-point group (worker processes lack them)."""
    return {
        PROCEDURES.group: PROCEDURES.snapshot(study.procedures),
        OBJECTIVES.group: OBJECTIVES.snapshot(study.objectives),
    }


class DesignEvaluator:
    """Compiles or loads the study's model once and evaluates designs on it.

    Parameters
    ----------
    spec:
        What to evaluate, see :class:`EvaluatorSpec`.
    model:
        The compiled model, if the caller has it already.
    """

    def __init__(self, spec: EvaluatorSpec, model=None):
        for registry in SHIPPED_REGISTRIES:
            registry.install(spec.plugins.get(registry.group, {}))
        self.spec = spec
        self.model = model if model is not None else load(spec.study.assembly).compile()

    def evaluate(self, codes: Sequence[int]) -> Evaluation:
        """Run the study's procedures on one design (1-based codes) and score it; never raises an AcausalError."""
        study = self.spec.study
        codes = tuple(int(code) for code in codes)
        started = time.perf_counter()
        results: dict = {}
        try:
            parameters = study.overrides(codes)
            for name, options in study.procedures.items():
                results[name] = run_procedure(self.model, name, parameters=parameters, **options)
            # The reference design is scored against itself: 0 on the signed objectives.
            reference = results if codes == study.reference_codes else self.spec.reference
            objectives = score_design(results, reference, study.objectives, study.objective_data)
            status, message = "ok", None
        except AcausalError as error:
            objectives, status, message = {}, "failed", str(error)
        return Evaluation(
            self.spec.model_hash,
            self.spec.settings_hash,
            codes,
            study.written_values(codes),
            results,
            objectives,
            status,
            message,
            time.perf_counter() - started,
        )

    def evaluate_chunk(self, chunk: Sequence[Sequence[int]]) -> list[Evaluation]:
        """:meth:`evaluate` every design of ``chunk``, in order."""
        return [self.evaluate(codes) for codes in chunk]

    def simulate(self, designs: Sequence[Sequence[int]]) -> Iterator[Evaluation]:
        """``simulate`` in this process: each design's evaluation as soon as it is done."""
        return map(self.evaluate, designs)


def chunks(designs: list, workers: int) -> list[list]:
    """``designs`` in a few chunks per worker (:data:`CHUNKS_PER_WORKER`), in order."""
    size = math.ceil(len(designs) / (max(workers, 1) * CHUNKS_PER_WORKER))
    return [designs[i : i + size] for i in range(0, len(designs), size)]


_WORKER: DesignEvaluator | None = None


def start_worker(spec: EvaluatorSpec) -> None:
    """Process-pool initializer: load the model once per worker."""
    global _WORKER
    _WORKER = DesignEvaluator(spec)


def evaluate_chunk_in_worker(chunk) -> list[Evaluation]:
    """Run in a pool's worker process: evaluate ``chunk`` on the worker's evaluator."""
    return _WORKER.evaluate_chunk(chunk)
