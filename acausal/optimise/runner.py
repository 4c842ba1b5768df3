"""Running a study: evaluate the reference, then search generation by generation through the store.

Each generation's designs are looked up in the evaluation store in one query on
the driver. Designs already stored are linked to the study (cache hits, free);
only the misses are simulated, in-process (``workers=1``) or in chunks on worker
processes that each compile or load the model once. Every evaluation is
committed as it arrives, in a transaction of its own: one design at a time in
process, a chunk's designs as its future completes on a pool or a Dask cluster.
A kill (``kill -9`` included) therefore loses only the designs in flight, at
most ``workers`` × the chunk size (:func:`chunks`). A design whose procedures
raise an :class:`AcausalError` is recorded as failed with its message, counts
towards the budget and gets a constraint violation, so it never reaches the
front. An evaluation's ``values`` are the design's catalogue values as written
(the design space's units, not SI), so ``evaluations.csv`` shows them as the
catalogue does; the study's evaluations are kept in the order they were
recorded.

The budget counts the unique designs simulated for the study, those of earlier,
interrupted runs included. The generation that would exceed it is cut: only its
first misses are simulated, the run stops there and the checkpoint stays at the
previous generation.

Resuming. Before the first generation and after every complete one, the search
writes ``<out>/checkpoint.json`` (:mod:`acausal.optimise.checkpoint`): data
only, never code. ``resume=True`` rebuilds the algorithm from it and the store,
or, without a usable checkpoint, warm-starts from the study's stored
evaluations. From a checkpoint the resumed search is the uninterrupted one,
design for design: the generation cut by the kill is proposed again from the
same random state, its designs that were committed come from the store, and
only those in flight are simulated again (the study's tests check both). Not
exact: a warm start (no usable checkpoint; its first population is every stored
evaluation), and a run whose checkpoint could not be written for several
generations (the replayed generations count as stalled).
"""

from __future__ import annotations

import os
import pickle
import sys
import time
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

import numpy as np
from pymoo.core.termination import NoTermination
from tqdm import tqdm

from acausal import load
from acausal.errors import InputDataError
from acausal.optimise.checkpoint import CHECKPOINT, Checkpoint
from acausal.optimise.cluster import AssemblyBundle, dask_simulate, open_client
from acausal.optimise.evaluator import (
    DesignEvaluator,
    EvaluatorSpec,
    chunks,
    evaluate_chunk_in_worker,
    plugin_snapshots,
    start_worker,
)
from acausal.optimise.front import study_front
from acausal.optimise.problem import (
    DesignProblem,
    evaluated_population,
    make_algorithm,
    objective_matrix,
)
from acausal.optimise.store import Evaluation, EvaluationStore
from acausal.optimise.study import Study

__all__ = [
    "StudyRun",
    "check_count",
    "evaluation_session",
    "run_study",
    "search",
]
#: Generations in a row without a new simulation after which the search is over
#: (a small design space can be exhausted before the budget is).
STALL_GENERATIONS = 50


class BudgetReached(Exception):
    """Raised inside a generation once the budget is spent; the generation is not completed."""


class GenerationEvaluator:
    """The problem's batch evaluator: store look-up, then the misses simulated and committed one by one.

    Parameters
    ----------
    study:
        The study.
    store:
        The evaluation store.
    study_id:
        The study's name in the store.
    spec:
        The evaluator spec (for the key parts).
    simulate:
        ``(list of codes) -> iterable of Evaluation``, one per design in any order,
        each as soon as it is done (so that it is committed then).
    budget:
        The study's budget; ``None`` for no limit (the reference design).
    """

    def __init__(self, study, store, study_id, spec, simulate, budget):
        self.study, self.store, self.study_id = study, store, study_id
        self.spec, self.simulate, self.budget = spec, simulate, budget
        self.hits = 0
        #: Designs the study had simulated before this session (set by :func:`evaluation_session`).
        self.simulated_before = store.simulated_count(study_id)
        #: Called with 1 after each design is committed (the progress bar).
        self.on_simulated = lambda count: None

    def evaluations(self, designs: Sequence[tuple[int, ...]]) -> dict[tuple[int, ...], Evaluation]:
        """The evaluations of ``designs`` (1-based codes), from the store or simulated.

        Each simulated design is committed in a transaction of its own as it
        arrives, so a kill loses only the designs still in flight.

        Raises
        ------
        BudgetReached
            After recording the misses the budget allows, if not all of them.
        """
        unique = list(dict.fromkeys(tuple(int(c) for c in codes) for codes in designs))
        found = self.store.lookup(self.spec.model_hash, self.spec.settings_hash, unique)
        # Linking a design this study simulated itself changes nothing.
        self.store.link(self.study_id, [found[codes].key for codes in unique if codes in found])
        self.hits += len(found)
        misses = [codes for codes in unique if codes not in found]
        allowed = misses
        if self.budget is not None:
            allowed = misses[: max(self.budget - self.store.simulated_count(self.study_id), 0)]
        for evaluation in self.simulate(allowed) if allowed else ():
            (recorded,) = self.store.record(self.study_id, [evaluation])
            found[recorded.codes] = recorded
            self.on_simulated(1)
        if len(allowed) < len(misses):
            raise BudgetReached
        return found

    def __call__(self, codes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        designs = [tuple(row) for row in codes.tolist()]
        found = self.evaluations(designs)
        return objective_matrix([found[d] for d in designs], self.study.objectives)


@dataclass
class StudyRun:
    """What a run did.

    Attributes
    ----------
    study_id:
        The study's name in the store: ``name/model hash/settings hash`` (shortened).
    simulated:
        Unique designs simulated for the study, over all its runs (the budget used).
    simulated_now:
        Of those, simulated by this run.
    hits:
        Designs this run found in the store instead of simulating them.
    generations:
        Complete generations of the algorithm (over all runs, when resumed).
    seconds:
        Wall-clock time of this run.
    stop_reason:
        ``"budget"``, or ``"stalled"`` when generations in a row found nothing new to
        simulate (a small design space can be exhausted before the budget).
    """

    study_id: str
    simulated: int
    simulated_now: int
    hits: int
    generations: int
    seconds: float
    stop_reason: str


@contextmanager
def evaluation_session(
    study: Study,
    store: EvaluationStore,
    workers: int = 1,
    budget: int | None = None,
    dask: str | None = None,
) -> Iterator[GenerationEvaluator]:
    """The study's batch evaluator, with the reference evaluated and the workers started.

    Compiles or loads the model, evaluates the reference design through the
    store, and starts ``workers`` worker processes (none for 1), or connects to
    the Dask scheduler at ``dask`` (:mod:`acausal.optimise.cluster`); they stop
    or disconnect when the ``with`` block ends.

    Parameters
    ----------
    study, store:
        The study and the evaluation store its designs are looked up in and committed to.
    workers:
        Worker processes; 1 evaluates in this process.
    budget:
        Unique designs the study may simulate; ``None`` for no limit.
    dask:
        A Dask scheduler's address; ``workers`` is then ignored.

    Yields
    ------
    GenerationEvaluator
        Its ``study_id`` names the study in the store.

    Raises
    ------
    InputDataError
        If ``workers`` or ``budget`` is not a whole number of at least 1, or the
        reference design fails.
    """
    check_count(workers, "--workers")
    if budget is not None:
        check_count(budget, "--budget")
    assembly = load(study.assembly)
    model = assembly.compile()
    spec = EvaluatorSpec(
        study, model.metadata["key"], study.settings_hash(), plugins=plugin_snapshots(study)
    )
    study_id = f"{study.name}/{spec.model_hash[:12]}/{spec.settings_hash[:12]}"
    simulated_before = store.simulated_count(study_id)
    local = DesignEvaluator(spec, model)
    reference = _evaluate_reference(
        study, store, study_id, local, study.reference_codes, "the reference design"
    )
    spec = EvaluatorSpec(
        study, spec.model_hash, spec.settings_hash, reference and reference.results, spec.plugins
    )
    local.spec = spec
    # Scored against the reference, so after it.
    _evaluate_reference(
        study, store, study_id, local, study.decision.reference_codes, "the decision's reference"
    )
    pool = client = None
    if dask is not None:
        _check_picklable(spec)
        client = open_client(dask)
        simulate = dask_simulate(client, spec, AssemblyBundle.of(assembly))
    elif workers > 1:
        _check_picklable(spec)
        pool = ProcessPoolExecutor(
            workers, mp_context=get_context("spawn"), initializer=start_worker, initargs=(spec,)
        )
        simulate = _chunked(pool, workers)
    else:
        simulate = local.simulate
    try:
        generation = GenerationEvaluator(study, store, study_id, spec, simulate, budget)
        generation.simulated_before = simulated_before
        yield generation
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)
        if client is not None:
            client.close()


def run_study(
    study: Study,
    out: str | os.PathLike,
    store: EvaluationStore,
    workers: int = 1,
    budget: int | None = None,
    resume: bool = False,
    progress: bool = True,
    dask: str | None = None,
) -> StudyRun:
    """Run ``study``: the reference design first, then the search until the budget is spent.

    Parameters
    ----------
    study:
        The study (:func:`acausal.optimise.study.load_study`).
    out:
        The output folder; the checkpoint is written there.
    store:
        The evaluation store.
    workers:
        Worker processes; 1 evaluates in this process.
    budget:
        Overrides the study's budget.
    resume:
        Continue from ``<out>/checkpoint.json``, or from the study's stored
        evaluations if there is no usable checkpoint.
    progress:
        Show a progress bar on stderr.
    dask:
        Evaluate on the Dask scheduler at this address instead of local workers.

    Raises
    ------
    InputDataError
        If the reference design fails, ``workers`` or ``budget`` is not a whole
        number of at least 1, or the Dask scheduler does not answer.
    """
    started = time.perf_counter()
    budget = study.budget if budget is None else budget
    out = Path(out)
    with evaluation_session(study, store, workers, budget, dask) as generation:
        algorithm, stop_reason = search(generation, out / CHECKPOINT, resume, progress)
    study_id = generation.study_id
    return StudyRun(
        study_id,
        store.simulated_count(study_id),
        store.simulated_count(study_id) - generation.simulated_before,
        generation.hits,
        algorithm.n_gen - 1 if algorithm.n_gen else 0,
        time.perf_counter() - started,
        stop_reason,
    )


def search(
    generation: GenerationEvaluator, checkpoint: Path, resume: bool = False, progress: bool = False
):
    """Run the study's algorithm on ``generation`` until its budget is spent or the search stalls.

    Parameters
    ----------
    generation:
        The batch evaluator (:func:`evaluation_session`, or one built on another
        ``simulate``, such as a look-up table in the search-quality test).
    checkpoint:
        The checkpoint file (``checkpoint.json``), written before the first and
        after every complete generation.
    resume:
        Continue from ``checkpoint``, or, without a usable one, from the study's
        stored evaluations.
    progress:
        Show a progress bar on stderr.

    Returns
    -------
    (algorithm, stop reason)
        The pymoo algorithm as it stopped, and ``"budget"`` or ``"stalled"``.
    """
    study, store, study_id = generation.study, generation.store, generation.study_id
    checkpoint = Checkpoint(checkpoint, study, study_id)
    saved = checkpoint.load(store.evaluations(study_id)) if resume else None
    if saved is not None:
        algorithm = _new_algorithm(study, None if saved.generations else saved.population)
        saved.restore(algorithm)
        stalled, simulated = saved.stalled, saved.simulated
    else:
        stored = store.evaluations(study_id) if resume else []
        algorithm = _new_algorithm(
            study, evaluated_population(stored, study.objectives) if stored else None
        )
        stalled, simulated = 0, store.simulated_count(study_id)
    algorithm.problem.evaluator = generation
    return algorithm, _search(algorithm, generation, checkpoint, stalled, simulated, progress)


def check_count(value, option: str) -> None:
    """Refuse a worker count or budget that is not a whole number of at least 1 (booleans included).

    Raises
    ------
    InputDataError
        Naming the option and the value.
    """
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise InputDataError(f"{option} {value!r}: give a whole number, at least 1")


def _check_picklable(spec: EvaluatorSpec) -> None:
    try:
        pickle.dumps(spec)
    except (pickle.PicklingError, AttributeError, TypeError) as error:
        raise InputDataError(
            f"the study cannot be sent to worker processes: {error}",
            hint="register procedures and objectives defined in a notebook or script through "
            "an entry-point group, or run with --workers 1",
        ) from None


def _chunked(pool: ProcessPoolExecutor, workers: int):
    """``simulate`` on the pool: a few chunks per worker, not one future per design."""

    def simulate(designs: list[tuple[int, ...]]) -> Iterator[Evaluation]:
        futures = [
            pool.submit(evaluate_chunk_in_worker, chunk) for chunk in chunks(designs, workers)
        ]
        for future in as_completed(futures):
            yield from future.result()

    return simulate


def _evaluate_reference(
    study, store, study_id, local: DesignEvaluator, codes, what: str
) -> Evaluation | None:
    """A reference design's evaluation (``what`` names it), through the store like any design.

    The search or the decision cannot go without it, so the budget does not stop
    it; if it is simulated for the study it counts towards the budget as any design.
    """
    if codes is None:
        return None
    generation = GenerationEvaluator(study, store, study_id, local.spec, local.simulate, None)
    evaluation = generation.evaluations([codes])[codes]
    if evaluation.status != "ok":
        raise InputDataError(
            f"{what} {list(codes)} failed: {evaluation.message}",
            hint="give a reference design that simulates",
        )
    return evaluation


def _new_algorithm(study, sampling):
    """The study's algorithm, set up with its seed; ``sampling`` an evaluated first population or ``None``."""
    algorithm = make_algorithm(study.algorithm, study.population, sampling)
    algorithm.setup(
        DesignProblem(study.levels, len(study.objectives)),
        termination=NoTermination(),
        seed=study.seed,
    )
    return algorithm


def _search(algorithm, generation, checkpoint, stalled: int, simulated: int, progress: bool):
    """Advance the algorithm generation by generation until the budget is spent; the stop reason.

    ``stalled`` and ``simulated`` are the stall count and the designs simulated
    for the study after the last complete generation (a resumed search's
    checkpoint has them): a generation stalls when it leaves the count unchanged.
    """
    store, study_id = generation.store, generation.study_id
    bar = tqdm(
        total=generation.budget,
        initial=store.simulated_count(study_id),
        unit="design",
        file=sys.stderr,
        disable=not progress,
    )
    reason = "budget"
    generation.on_simulated = bar.update
    checkpoint.save(algorithm, stalled, simulated)
    with bar:
        # The algorithm never terminates itself (NoTermination): the budget stops it.
        while store.simulated_count(study_id) < generation.budget:
            try:
                algorithm.next()
            except BudgetReached:
                break
            finally:
                bar.n = store.simulated_count(study_id)
                front = study_front(store.evaluations(study_id), generation.study.objectives)
                bar.set_postfix(hits=generation.hits, front=len(front), refresh=True)
            before, simulated = simulated, store.simulated_count(study_id)
            stalled = stalled + 1 if simulated == before else 0
            checkpoint.save(algorithm, stalled, simulated)
            if stalled >= STALL_GENERATIONS:
                reason = "stalled"
                break
    return reason
