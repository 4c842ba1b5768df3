"""The sim-to-real diagnosis: localise the gap, calibrate the baseline with its tolerances, credit effects.

Hypotheses nest. H_tol is the baseline with its declared calibration set (the
assembly's ``calibration:`` ranges, as ``acausal calibrate`` fits them) and the
nuisance set: each manufacturing tolerance of the measurement set's
``tolerances:`` (± per cent on a parameter) and the force and displacement
gains (``gains:``), each a relative deviation δ within ± its tolerance with a
Gaussian prior of σ = tolerance/2 (2σ = the tolerance). H_k adds effect k's
parameters (:mod:`acausal.diagnose.effects`), started at their null values.
H_tol+t releases the tolerance on path t from the nuisance set: ranged over
± :data:`RELEASE_RANGE` tolerances, no prior. It competes with the effects in
every greedy step and is judged by the same rules, except that its 90 % interval
must lie outside the tolerance's band (not merely exclude its null); accepted, the
tolerance is out of spec (``verdict.out_of_spec``), not physics. A nuisance
parameter at its bound says the same more weakly: a calibration set can absorb a
tolerance that its prior holds back.

Each hypothesis is fitted by bounded least squares on the stacked z residuals
of the calibration tests and the prior residuals δ/σ (scipy's trust-region
reflective method; a forward-difference Jacobian, Broyden-updated between
refreshes; converged when an iteration gains < 0.01 in ½Σz² and a differenced
Jacobian's Gauss–Newton step promises < 0.1), and scored out of
sample: grouped K-fold over test conditions (K = min(4, conditions); a
condition is one test at one velocity, or one spectrum), never over samples,
each held-out cell predicted by the fit on the other folds. Validation tests
(``use: validation``) are never fitted and are scored with the fit on all
calibration tests.

- ``gap`` = √(mean z²) over the held-out cells (1 = the noise floor);
- ``gap_before`` = the calibrated baseline's (H_tol), the gap effects must explain;
- before a greedy step fits candidates, :func:`screen` scores each by its
  fingerprint (one or two extra model runs) and only the best are fitted, each
  started at its linearised best point, the rest of its unknowns where the
  hypothesis it extends ended on the same tests (fold by fold: a fold's start
  never saw the fold's tests);
- an effect is accepted when its held-out improvement ΔL = ½(Σz²_tol − Σz²_k)
  over the dispersion φ = max(1, G_k²) of its held-out cells (the ``evidence``,
  :func:`_judge`) exceeds :data:`ACCEPTANCE_THRESHOLD`, its training ΔBIC = Δχ² − p·ln n is
  positive (χ² of the full fit's cells and prior residuals, what the fit
  minimises), no parameter sits at a range end, the 90 % interval of each
  added parameter excludes its null, and, where the set has both sine tests and
  spectra, fitted on either it predicts the other no worse than τ (ΔL across
  views > −τ: an effect that only absorbs one view's residual spoils the
  other's); effects are added greedily, each step the passing candidate of
  largest evidence, while one still passes;
- ``shrink`` = gap_before / gap_after; ``closed`` = (G0² − G²)/(G0² − 1) clipped to [0, 1].

The force gain scales the model's force (the load cell reads g·F); the
displacement gain scales the measured stroke, so the unit truly ran at
v/g_x when the record says v.
"""

from __future__ import annotations

import math
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, replace
from multiprocessing import get_context

import numpy as np
from scipy.optimize import least_squares, lsq_linear, nnls

from acausal import load
from acausal.diagnose.calibrate import (
    AT_BOUND,
    DIFFERENCE_STEP,
    CalibrationError,
    Observations,
    evaluate,
    observations_of,
    peak_forces_at,
    start_values,
)
from acausal.diagnose.effects import available_effects, changed_model, effect_targets, get_effect
from acausal.diagnose.localise import (
    FORCE_FLOOR,
    PSD_FLOOR_DB,
    Cell,
    fixed_regions,
    gap,
    localise,
)
from acausal.diagnose.plausibility import check_units
from acausal.errors import AcausalError, UnknownNameError, did_you_mean
from acausal.procedures import signals
from acausal.procedures.nvh import READ_OUT_FREQUENCIES

__all__ = ["ACCEPTANCE_THRESHOLD", "Hypothesis", "diagnose"]

#: Held-out evidence (ΔL over the dispersion) an effect must exceed. PROVISIONAL: to be
#: frozen from null runs of the validation benchmark
#: (``bench/monotube_validation.py --frozen``; ≤ 5 % may pass).
ACCEPTANCE_THRESHOLD = 2.0
#: A gap this close to the noise floor needs no effect.
GAP_AT_NOISE = 1.2
#: Each hypothesis is fitted 1 + K times: K = 4 keeps six sine tests and an NVH record
#: within the issue's aim of 10 minutes (8.7; K = 6 costs 7/5 as much), each fold still
#: training on >= 3/4 of them.
MAX_FOLDS = 4
#: Screening (:func:`screen`): fitted in full are the SCREEN_KEEP best candidates and any
#: scoring over SCREEN_SCORE, never one below SCREEN_FLOOR (it cannot reduce the residual).
SCREEN_KEEP = 3
SCREEN_SCORE = 0.2
SCREEN_FLOOR = 1e-3
CONFUSABLE_COSINE = 0.9
INTERVAL_Z = 1.6449  # two-sided 90 %
#: Least-squares function evaluations per descent of a hypothesis fit (max_nfev).
MAX_HYPOTHESIS_EVALUATIONS = 150
#: A fit has converged when an iteration lowers ½Σz² by less than FIT_TOLERANCE (ΔL is
#: judged against τ = 2; the last 0.06 of a fit took 60 % of its evaluations), or when its
#: step is below STEP_TOLERANCE of the ranges, a tenth of the difference step.
FIT_TOLERANCE = 0.01
STEP_TOLERANCE = 1e-3
#: Between finite-difference Jacobians, at most BROYDEN_UPDATES rank-one updates from the
#: steps taken (free: each step's residuals are computed anyway). Where scipy stops, a
#: differenced Jacobian's bounded Gauss–Newton step must promise less than RECHECK_GAIN
#: in ½Σz², else the fit continues from there (at most FIT_RESTARTS times).
BROYDEN_UPDATES = 2
RECHECK_GAIN = 0.1
FIT_RESTARTS = 3
#: A tolerance released from the nuisance set (:func:`_with_release`) ranges over ± this
#: many tolerances, with no prior: beyond, it is a wrong part, not a tolerance.
RELEASE_RANGE = 6.0
RELEASE_PREFIX = "tolerance:"
GAIN_PATHS = {"force_percent": "gain:force", "displacement_percent": "gain:displacement"}


@dataclass
class Hypothesis:
    """The baseline with its calibration and nuisance sets, and the effects added to it."""

    model: object
    base: dict[str, float]
    ranges: dict[str, tuple[float, float]]  # calibration set and effect parameters [SI]
    tolerances: dict[str, float]  # {path or gain: fraction}, the δ bounds; σ = fraction/2
    effects: list = field(default_factory=list)  # [(effect, options)]
    # {effect parameter: ((path, law), ...)}: what each sets (acausal.diagnose.effects.Target)
    effect_paths: dict[str, tuple] = field(default_factory=dict)
    nulls: dict[str, float] = field(default_factory=dict)  # effect parameters' null values
    assembly: object = None  # the baseline's file: a worker process rebuilds the model from it
    defaults: dict[str, float] = field(default_factory=dict)  # the model's own parameter values
    # Where the fit starts an effect's parameters, if not at the null (from screening).
    starts: dict[str, float] = field(default_factory=dict)
    # {path: tolerance fraction}: tolerances released from the nuisance set, now ranged
    # (their null: the extended fit's value) with no prior.
    released: dict[str, float] = field(default_factory=dict)

    def __getstate__(self):
        # A compiled model does not pickle; the worker loads it from its compile cache.
        return {**self.__dict__, "model": None}

    def __setstate__(self, state):
        self.__dict__.update(state)
        if self.model is None:
            self.model = changed_model(self.assembly, self.effects)

    @property
    def name(self) -> str:
        names = [effect.name for effect, _ in self.effects]
        return "+".join(names + [RELEASE_PREFIX + path for path in self.released]) or "baseline"

    def spec(self, path: str) -> tuple[float, float]:
        """A released tolerance's band: the unit's value ± its tolerance."""
        return _band(self.base[path], self.released[path])

    def unknowns(self) -> int:
        return len(self.ranges) + len(self.tolerances)

    @property
    def calibration_set(self) -> list[str]:
        """The declared calibration set: the ranged paths that are no effect's and not released."""
        return [path for path in self.ranges if path not in self.nulls]


@dataclass
class FitResult:
    values: dict[str, float]  # ranged parameters [SI]
    deviations: dict[str, float]  # nuisance δ (fractions)
    at_bound: list[str]
    evaluations: int
    seconds: float
    intervals: dict[str, tuple[float, float]] = field(default_factory=dict)  # 90 %, ranged
    cost: float = math.nan  # ½Σr² at the end, the priors' residuals included


def _intervals(jacobian, x, names, low, width) -> dict[str, tuple[float, float]]:
    """Linearised (Laplace) 90 % intervals of the ranged parameters, clipped to their ranges.

    The residuals are z-scores and prior residuals, of unit variance, so the scaled
    unknowns' covariance is (JᵀJ)⁻¹ at the fit (pseudo-inverse: an unidentifiable
    direction gets its whole range). Not a profile likelihood: near a range end or
    for a threshold effect the true interval is asymmetric.
    """
    covariance = np.linalg.pinv(jacobian.T @ jacobian)
    intervals = {}
    for index, name in enumerate(names):
        spread = INTERVAL_Z * math.sqrt(max(covariance[index, index], 0.0))
        lower, upper = max(x[index] - spread, 0.0), min(x[index] + spread, 1.0)
        if not np.isfinite(spread) or spread == 0.0:
            lower, upper = 0.0, 1.0
        intervals[name] = (
            float(low[index] + width[index] * lower),
            float(low[index] + width[index] * upper),
        )
    return intervals


def _trial(hypothesis: Hypothesis, values: dict, deviations: dict):
    """The model parameters, velocity scale and force scale of a trial point."""
    parameters = dict(hypothesis.base)
    for path, delta in deviations.items():
        if not path.startswith("gain:"):
            parameters[path] = hypothesis.base[path] * (1.0 + delta)
    for name, value in values.items():
        if name not in hypothesis.effect_paths:
            parameters[name] = value
    # Effects act on the calibrated, toleranced unit: a law reads those values.
    unit = {**hypothesis.defaults, **parameters}
    for name, value in values.items():
        for path, law in hypothesis.effect_paths.get(name, ()):
            parameters[path] = law(value, path, unit)
    return (
        parameters,
        1.0 / (1.0 + deviations.get("gain:displacement", 0.0)),
        1.0 + deviations.get("gain:force", 0.0),
    )


def cells_of(hypothesis, values, deviations, observations: Observations) -> list[Cell]:
    """Every observation's cell, predicted at the trial point."""
    parameters, velocity_scale, force_scale = _trial(hypothesis, values, deviations)
    return predicted_cells(hypothesis.model, parameters, observations, velocity_scale, force_scale)


def predicted_cells(
    model, parameters, observations: Observations, velocity_scale=1.0, force_scale=1.0
) -> list[Cell]:
    """Every observation's cell, ``model`` run at ``parameters`` through the rig's gains.

    The sine tests are commanded at ``velocity_scale`` times their measured velocities
    (a displacement gain), and their forces read ``force_scale`` times the model's.
    """
    driven = observations.select(
        points=[replace(p, velocity=p.velocity * velocity_scale) for p in observations.points],
        loops=[
            replace(loop, velocity=loop.velocity * velocity_scale) for loop in observations.loops
        ],
    )
    evaluation = evaluate(model, parameters, driven)
    cells = [
        Cell(
            "force_velocity",
            point.test,
            point.direction,
            point.velocity,
            float(measured),
            float(predicted * force_scale),
            float(sigma),
            FORCE_FLOOR * abs(float(measured)),
            f"{point.test}@{point.velocity:g}",
        )
        for point, measured, predicted, sigma in zip(
            observations.points,
            evaluation.measured,
            evaluation.predicted,
            evaluation.sigma,
            strict=True,
        )
    ]
    for spectrum, predicted in zip(observations.spectra, evaluation.spectra, strict=True):
        cells += [
            Cell(
                "psd",
                spectrum.test,
                None,
                f,
                float(m),
                float(p),
                observations.psd_dB,
                PSD_FLOOR_DB,
                spectrum.test,
            )
            for f, m, p in zip(READ_OUT_FREQUENCIES, spectrum.measured, predicted, strict=True)
        ]
    width = 360.0 / signals.LOOP_SECTORS
    for loop, (measured, predicted, sigma) in zip(
        observations.loops, evaluation.loops, strict=True
    ):
        # A shape: the force gain cancels, and the practical floor is 2 % of the RMS.
        cells += [
            Cell(
                "loop",
                loop.test,
                signals.sector_direction(sector),
                (sector + 0.5) * width,
                float(measured[sector]),
                float(predicted[sector]),
                float(sigma[sector]),
                FORCE_FLOOR,
                f"{loop.test}@{loop.velocity:g}",
            )
            for sector in range(signals.LOOP_SECTORS)
        ]
    return cells


def fit(
    hypothesis: Hypothesis, observations: Observations, warm: FitResult | None = None
) -> FitResult:
    """MAP fit of the ranged parameters and the nuisance deviations on ``observations``.

    ``warm``: the fit of the hypothesis this one extends, on the same tests; it starts
    where that one ended (the added effect where screening points, or at its null).
    """
    names = list(hypothesis.ranges)
    nuisance = list(hypothesis.tolerances)
    low = np.array([hypothesis.ranges[n][0] for n in names])
    width = np.array([hypothesis.ranges[n][1] for n in names]) - low
    fractions = np.array([hypothesis.tolerances[n] for n in nuisance])
    start = start_values(
        hypothesis.model,
        hypothesis.base,
        {n: r for n, r in hypothesis.ranges.items() if n not in hypothesis.effect_paths},
    )
    # Effects start where screening points, else at their null (the baseline); where
    # the hypothesis extended ended, if given.
    begin = {**start, **hypothesis.nulls, **hypothesis.starts}
    nested = {**start, **hypothesis.nulls}
    deviations = dict.fromkeys(nuisance, 0.0)
    if warm is not None:
        for values in (begin, nested):
            values.update({n: v for n, v in warm.values.items() if n in hypothesis.ranges})
        deviations.update({n: d for n, d in warm.deviations.items() if n in deviations})
        # A tolerance released by this hypothesis: where its deviation ended on these tests.
        for path, delta in warm.deviations.items():
            if path in hypothesis.released:
                nested[path] = hypothesis.base[path] * (1.0 + delta)
                if path not in hypothesis.starts:
                    begin[path] = nested[path]

    def scaled(values):
        # Every unknown is scaled to [0, 1]; a nuisance deviation δ = (2x − 1)·tolerance, so
        # δ = 0 is x = 0.5. (scipy's trust region starts as large as |x0|: not at 0.)
        return np.array(
            [(values[n] - low[i]) / width[i] for i, n in enumerate(names)]
            + [(deviations[n] / f + 1.0) / 2.0 for n, f in zip(nuisance, fractions, strict=True)]
        )

    def unpack(x):
        values = {n: float(v) for n, v in zip(names, low + width * x[: len(names)], strict=True)}
        deviations = {
            n: float((2.0 * u - 1.0) * f)
            for n, u, f in zip(nuisance, x[len(names) :], fractions, strict=True)
        }
        return values, deviations

    evaluations = [0]

    def residuals(x):
        values, deviations = unpack(x)
        evaluations[0] += 1
        try:
            cells = cells_of(hypothesis, values, deviations, observations)
        except AcausalError as error:
            raise CalibrationError(
                f"the model run failed at {values} {deviations}: {error}"
            ) from None
        # σ = tolerance/2, so the prior residual δ/σ is 2·(2x − 1).
        return np.concatenate([[c.z for c in cells], 2.0 * (2.0 * x[len(names) :] - 1.0)])

    began = time.perf_counter()
    lower = np.zeros(len(names) + len(nuisance))
    upper = np.ones(len(names) + len(nuisance))
    last: dict = {}

    def cached(x):
        if last.get("x") is None or not np.array_equal(last["x"], x):
            last.update(x=np.array(x), r=residuals(x))
        return last["r"]

    def cost(x):
        return 0.5 * float(np.sum(cached(x) ** 2))

    def descend(point):
        """The end of the fit from ``point``: its cost, the point and its Jacobian there."""
        jacobian = _Jacobian(cached, residuals, upper)
        # scipy's ftol is relative to the cost; the cost only falls, so this bounds the
        # last iteration's gain by FIT_TOLERANCE.
        start_cost = cost(point)
        for _ in range(1 + FIT_RESTARTS):
            began_at = point
            point = least_squares(
                cached,
                began_at,
                jac=jacobian,
                bounds=(lower, upper),
                method="trf",
                ftol=min(FIT_TOLERANCE / max(start_cost, FIT_TOLERANCE), 0.1),
                xtol=STEP_TOLERANCE,
                max_nfev=MAX_HYPOTHESIS_EVALUATIONS,
            ).x
            # scipy stops on a small step, which a shrunken trust region also gives:
            # converged is what a differenced Jacobian's Gauss–Newton step says.
            matrix = jacobian.matrix if jacobian.exact_at(point) else jacobian.differenced(point)
            if np.array_equal(point, began_at):
                break  # what it promises, no step realises: the residuals' noise, not a slope
            if _gauss_newton_gain(matrix, cached(point), point, lower, upper) < RECHECK_GAIN:
                break
        return cost(point), point, jacobian

    end = descend(np.clip(scaled(begin), lower, upper))
    # The hypothesis extended, at its optimum with the added effect at its null, is a point
    # of this one: a fit from screening's start that ends worse (a threshold effect
    # started past it, on a view it spoils) starts again from there.
    if warm is not None and begin != nested and end[0] > warm.cost + FIT_TOLERANCE:
        end = min(end, descend(np.clip(scaled(nested), lower, upper)), key=lambda e: e[0])
    final_cost, point, jacobian = end
    values, deviations = unpack(point)
    at_bound = [
        n
        for n, x, lo, hi in zip([*names, *nuisance], point, lower, upper, strict=True)
        if min(x - lo, hi - x) < AT_BOUND * (hi - lo)
        # An effect at its null is the baseline, not a parameter pinned by the data.
        and not (
            n in hypothesis.nulls
            and abs(low[names.index(n)] + width[names.index(n)] * x - hypothesis.nulls[n])
            <= AT_BOUND * width[names.index(n)]
        )
    ]
    intervals = _intervals(jacobian.matrix, point, names, low, width)
    return FitResult(
        values,
        deviations,
        at_bound,
        evaluations[0],
        time.perf_counter() - began,
        intervals,
        final_cost,
    )


class _Jacobian:
    """A fit's Jacobian in the scaled space, Broyden-updated between differenced ones.

    Differenced: forward differences of a fixed step (scipy's relative step vanishes
    at an effect's null, x = 0, where fits start). Updated: Broyden's rank-one
    correction J + (Δr − J·Δx)Δxᵀ/(Δxᵀ·Δx) from the step since the last one, at most
    :data:`BROYDEN_UPDATES` times in a row.
    """

    def __init__(self, cached, residuals, upper):
        self.cached = cached  # the residuals, remembered at the last point
        self.residuals = residuals  # the residuals, for a difference column
        self.upper = upper
        self.point = None
        self.at_point = None  # the residuals at ``point``
        self.matrix = None
        self.updates = 0

    def exact_at(self, x) -> bool:
        return self.updates == 0 and self.point is not None and np.array_equal(self.point, x)

    def differenced(self, x) -> np.ndarray:
        base = self.cached(x)
        columns = []
        for index in range(len(x)):
            step = (
                DIFFERENCE_STEP
                if x[index] + DIFFERENCE_STEP <= self.upper[index]
                else -DIFFERENCE_STEP
            )
            moved = np.array(x)
            moved[index] += step
            columns.append((self.residuals(moved) - base) / step)
        return self._keep(x, base, np.array(columns).T, 0)

    def __call__(self, x) -> np.ndarray:
        if self.point is not None and np.array_equal(self.point, x):
            return self.matrix
        if self.point is None or self.updates >= BROYDEN_UPDATES:
            return self.differenced(x)
        base = self.cached(x)
        step = x - self.point
        change = base - self.at_point - self.matrix @ step
        return self._keep(
            x, base, self.matrix + np.outer(change, step) / (step @ step), self.updates + 1
        )

    def _keep(self, x, base, matrix, updates) -> np.ndarray:
        self.point, self.at_point, self.matrix, self.updates = np.array(x), base, matrix, updates
        return matrix


def _gauss_newton_gain(jacobian, residuals, x, lower, upper) -> float:
    """How much ½Σr² the bounded Gauss–Newton step from ``x`` promises to remove."""
    step = lsq_linear(jacobian, -residuals, bounds=(lower - x, upper - x)).x
    return 0.5 * float(residuals @ residuals - np.sum((residuals + jacobian @ step) ** 2))


def folds_of(observations: Observations) -> list[set[str]]:
    """Grouped folds over the calibration tests' conditions, round robin over their order."""
    conditions = list(
        dict.fromkeys(
            [f"{p.test}@{p.velocity:g}" for p in observations.points if p.use == "calibration"]
            + [s.test for s in observations.spectra if s.use == "calibration"]
        )
    )
    count = min(MAX_FOLDS, len(conditions))
    return [set(conditions[k::count]) for k in range(count)]


def _part(observations: Observations, keep) -> Observations:
    return observations.select(
        points=[p for p in observations.points if keep(p.use, f"{p.test}@{p.velocity:g}")],
        spectra=[s for s in observations.spectra if keep(s.use, s.test)],
        loops=[o for o in observations.loops if keep(o.use, f"{o.test}@{o.velocity:g}")],
    )


@dataclass
class Scored:
    """A hypothesis fitted on everything and scored out of sample."""

    hypothesis: Hypothesis
    full: FitResult
    heldout: list[Cell]  # calibration cells, each predicted by the fold that left it out
    validation: list[Cell]
    training: list[Cell]  # calibration cells at the full fit
    folds: list[FitResult] = field(default_factory=list)  # each fold's fit, in folds_of order

    @property
    def fold_evaluations(self) -> int:
        """Model evaluations of the fold fits (the cost of scoring out of sample)."""
        return sum(result.evaluations for result in self.folds)

    @property
    def heldout_gap(self) -> float:
        return gap(self.heldout)

    def chi_square(self, cells) -> float:
        return float(sum(c.z**2 for c in cells))

    @property
    def objective(self) -> float:
        """The full fit's training χ² with its prior residuals Σ(δ/σ)²: what the fit minimised."""
        prior = sum(
            (2.0 * delta / self.hypothesis.tolerances[name]) ** 2
            for name, delta in self.full.deviations.items()
        )
        return self.chi_square(self.training) + prior


def _fold_cells(
    hypothesis: Hypothesis, training: Observations, held: Observations, warm=None
) -> tuple[list[Cell], FitResult]:
    """Fit on ``training`` (from ``warm``, if given); the ``held`` cells predicted by it, and it."""
    result = fit(hypothesis, training, warm)
    return cells_of(hypothesis, result.values, result.deviations, held), result


def score(
    hypothesis: Hypothesis, observations: Observations, pool=None, extends: Scored | None = None
) -> Scored:
    """Fit ``hypothesis`` on all calibration tests and on each fold's complement (on ``pool``).

    ``extends``: the scored hypothesis this one adds an effect to. Each fit starts where
    that one's fit on the same tests ended: a fold's start never saw the fold's own
    tests, and at the added effect's null the start is the smaller hypothesis's optimum.

    Raises
    ------
    CalibrationError
        If a fit fails (:func:`score_all` returns the error instead).
    """
    scored = score_all({hypothesis.name: hypothesis}, observations, pool, extends)
    outcome = scored[hypothesis.name]
    if isinstance(outcome, CalibrationError):
        raise outcome
    return outcome


def score_all(
    hypotheses: dict[str, Hypothesis],
    observations: Observations,
    pool=None,
    extends: Scored | None = None,
) -> dict[str, Scored | CalibrationError]:
    """:func:`score` for each of ``hypotheses`` (all extending ``extends``).

    On ``pool`` every fit of every hypothesis is submitted at once, so that no process
    waits for another hypothesis's slowest fold. A hypothesis whose fit fails maps to
    its :class:`CalibrationError`.
    """
    calibration = _part(observations, lambda use, _: use == "calibration")
    if not calibration.points and not calibration.spectra:
        raise CalibrationError("the measurement set has no calibration test to fit")
    # The full fit predicts every test: its training cells and the validation tests.
    scored_part = _part(observations, lambda use, _: use in ("calibration", "validation"))
    splits = [(None, calibration, scored_part)] + [
        (
            index,
            _part(observations, lambda use, c, fold=fold: use == "calibration" and c not in fold),
            _part(observations, lambda use, c, fold=fold: use == "calibration" and c in fold),
        )
        for index, fold in enumerate(folds_of(observations))
    ]
    jobs = {
        (name, index): (
            hypothesis,
            training,
            held,
            None if extends is None else extends.full if index is None else extends.folds[index],
        )
        for name, hypothesis in hypotheses.items()
        for index, training, held in splits
    }
    futures = {key: pool.submit(_fold_cells, *job) for key, job in jobs.items()} if pool else {}
    outcomes = {}
    for key, job in jobs.items():
        try:
            outcomes[key] = futures[key].result() if pool else _fold_cells(*job)
        except CalibrationError as error:
            outcomes[key] = error
    scored = {}
    use_of = _uses(observations)
    for name, hypothesis in hypotheses.items():
        mine = [outcomes[name, index] for index, _, _ in splits]
        failed = [outcome for outcome in mine if isinstance(outcome, CalibrationError)]
        if failed:
            scored[name] = failed[0]
            continue
        (predicted, full), *folds = mine
        uses = [use_of[cell.test] for cell in predicted]
        scored[name] = Scored(
            hypothesis,
            full,
            [cell for cells, _ in folds for cell in cells],
            [c for c, use in zip(predicted, uses, strict=True) if use == "validation"],
            [c for c, use in zip(predicted, uses, strict=True) if use == "calibration"],
            [result for _, result in folds],
        )
    return scored


def closed_share(before: float, after: float) -> float:
    """The share of the excess gap closed, (G0² − G²)/(G0² − 1), within [0, 1]."""
    if not before > 1.0:
        return 0.0
    return float(min(max((before**2 - after**2) / (before**2 - 1.0), 0.0), 1.0))


def diagnose(
    measurement,
    effect_names=None,
    parameters=None,
    workers: int = 1,
    acceptance_threshold: float = ACCEPTANCE_THRESHOLD,
) -> dict:
    """Diagnose a measurement set (:func:`acausal.diagnose.load_measurement_set`).

    Parameters
    ----------
    measurement:
        The measurement set.
    effect_names:
        The candidate effects; default all available.
    parameters:
        Fixed overrides ``{path: SI value}`` on top of the unit's (``--set-file``).
    workers:
        Processes fitting the cross-validation folds (1: all in this one).
    acceptance_threshold:
        τ, the held-out evidence (ΔL over the dispersion) an effect must exceed (default:
        the provisional :data:`ACCEPTANCE_THRESHOLD`; a benchmark's null runs freeze their
        own).

    Returns
    -------
    dict
        The report (see :mod:`acausal.cli.diagnose`).
    """
    if workers <= 1:
        return _diagnose(measurement, effect_names, parameters, None, acceptance_threshold)
    with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool:
        return _diagnose(measurement, effect_names, parameters, pool, acceptance_threshold)


def _diagnose(measurement, effect_names, parameters, pool, threshold) -> dict:
    began = time.perf_counter()
    # Names first: a misspelt effect must not wait for the baseline's fit.
    names = list(effect_names) if effect_names else list(available_effects())
    candidates = {name: get_effect(name) for name in names}
    model = load(measurement.assembly).compile()
    base = {**measurement.base_parameters(model), **(parameters or {})}
    observations = observations_of(measurement, loops=True)
    # The declared calibration set (empty is allowed: the tolerances may be all there is).
    ranges = {
        path: (limits["min"], limits["max"])
        for path, limits in model.metadata.get("calibration", {}).items()
    }
    tolerances = _tolerances(measurement, model, ranges)
    # A tolerance is relative to the unit's value, else the assembly's own.
    defaults = model.default_parameters()
    base = {**{p: defaults[p] for p in tolerances if p in defaults}, **base}
    # The assembly's own values stand in where the unit gives none (the calibration set's).
    baseline = Hypothesis(
        model, base, dict(ranges), tolerances, assembly=measurement.assembly, defaults=defaults
    )
    check_units(observations, peak_forces_at(model, base, observations), measurement.location)
    nominal = cells_of(baseline, {}, {}, observations)
    use_of = _uses(observations)
    calibration_nominal = [c for c in nominal if use_of[c.test] == "calibration"]
    accepted: list[tuple[str, Scored]] = []  # (effect or released tolerance, its fit)
    current = score(baseline, observations, pool)
    baseline_scored = current
    # Asked for (by name, or configured in the measurement set): must apply. Otherwise an
    # effect whose default ports this assembly lacks is set aside, and said so.
    not_applicable = {}
    for name, effect in list(candidates.items()):
        if effect_names or name in measurement.effects:
            continue
        try:
            changed_model(measurement.assembly, [(effect, {})])
        except AcausalError as error:
            not_applicable[name] = error.message
            del candidates[name]
    # Each tolerance on a parameter may be out of spec: a candidate like an effect (on a
    # parameter of value 0 a relative tolerance has no band).
    candidates.update(
        {RELEASE_PREFIX + p: None for p in tolerances if p not in GAIN_PATHS.values() and base[p]}
    )
    tried = []
    screenings = []
    views = CrossViews(
        observations, {n: v for n, v in current.full.values.items() if n in ranges}, pool
    )
    while candidates:
        hypotheses = {
            name: _with_release(current, name.removeprefix(RELEASE_PREFIX))
            if effect is None
            else _with_effect(current, name, effect, measurement)
            for name, effect in candidates.items()
        }
        screening = screen(current, hypotheses, observations)
        screenings.append(screening)
        for candidate in screening["candidates"]:
            hypothesis = hypotheses[candidate["name"]]
            hypothesis.starts = {**hypothesis.starts, **candidate["start"]}
        fitted = {name: hypotheses[name] for name in hypotheses if name in screening["fitted"]}
        round_scores = [
            # A candidate the model cannot run across its range is not credited.
            (name, None, {"accepted": False, "failed": str(scored)})
            if isinstance(scored, CalibrationError)
            else (name, scored, _judge(current, scored, threshold))
            for name, scored in score_all(fitted, observations, pool, extends=current).items()
        ]
        round_scores.sort(key=lambda item: item[2].get("evidence", -math.inf), reverse=True)
        # The best that passes: a better-fitting candidate that fails (at a range end, its
        # null inside its interval, a view it predicts worse) does not hide one that passes.
        chosen = None
        for name, scored, judgement in round_scores:
            if judgement["accepted"] and views.parts:
                judgement.update(
                    _judge_across_views(
                        views.gains(current, scored),
                        views.support(current, scored),
                        threshold,
                        judgement["delta_nll"],
                    )
                )
            if judgement["accepted"]:
                chosen = (name, scored)
                break
        step = len(accepted)
        tried += [(name, scored, judgement, step) for name, scored, judgement in round_scores]
        tried += [
            (name, None, {"accepted": False, "screened_out": True}, step)
            for name in hypotheses
            if name not in screening["fitted"]
        ]
        if chosen is None:
            break
        name, scored = chosen
        accepted.append((name, scored))
        current = scored
        del candidates[name]
    report = _report(
        measurement,
        observations,
        calibration_nominal,
        baseline_scored,
        current,
        accepted,
        tried,
        time.perf_counter() - began,
    )
    report["acceptance_threshold"] = {
        "evidence": threshold,
        "provisional": threshold == ACCEPTANCE_THRESHOLD,
    }
    report["not_applicable"] = not_applicable
    report["screening"] = screenings
    report["cross_view"] = views.report(baseline_scored, current) if views.parts else {}
    report["seconds"] = time.perf_counter() - began
    return report


class CrossViews:
    """Each view's cells predicted by a hypothesis fitted on the other views, computed once.

    Views: the sine tests (peak forces and loops) and the spectra; none unless the
    measurement set's calibration tests have both. A physical effect predicts the
    view it was not fitted on; one that only absorbs a view's residual does not.

    Refitted on one view are the effects and the nuisance set (which has its priors);
    the calibration set is held at ``calibrated``, the baseline's fit on every view,
    for every hypothesis alike. One view does not identify it: fitted with a blind
    lost charge on a 5 s spectrum alone, the compression preload fell tenfold and
    the rebound valve's gap went to its bound, and the peak forces predicted were
    lost (gap 15.5 against the baseline's 6.5): that judged the preload, not the charge.
    """

    def __init__(self, observations: Observations, calibrated: dict[str, float], pool=None):
        calibration = _part(observations, lambda use, _: use == "calibration")
        self.calibrated = calibrated
        self.pool = pool
        self.parts = {}
        if calibration.points and calibration.spectra:
            # The loops go with the peak forces: both are read from the sine tests.
            sines = calibration.select(spectra=[])
            spectra = calibration.select(points=[], loops=[])
            self.parts = {"force_velocity": (spectra, sines), "psd": (sines, spectra)}
        self.calibration = calibration
        # id → (the hypothesis, kept alive so that its id is not reused, its cells, its
        # fits on each view).
        self._cells: dict[int, tuple[Hypothesis, dict, dict[str, FitResult]]] = {}

    def cells(
        self, scored: Scored, extends: Scored | None = None
    ) -> dict[str, tuple[list[Cell], list[Cell]]]:
        """``{view: (its cells, the fitted views' cells)}`` of ``scored``'s hypothesis fitted
        on the other views (its two fits on the pool, if any); each fit starts where that
        of ``extends``, the hypothesis it adds an effect to, ended on the same view."""
        hypothesis = scored.hypothesis
        if id(hypothesis) not in self._cells:
            held = replace(
                hypothesis,
                base={**hypothesis.base, **self.calibrated},
                ranges={n: r for n, r in hypothesis.ranges.items() if n not in self.calibrated},
            )
            warm = {} if extends is None else self._cells[id(extends.hypothesis)][2]
            jobs = {
                view: (held, fitted, self.calibration, warm.get(view))
                for view, (fitted, _) in self.parts.items()
            }
            if self.pool:
                futures = {v: self.pool.submit(_fold_cells, *job) for v, job in jobs.items()}
                outcomes = {v: future.result() for v, future in futures.items()}
            else:
                outcomes = {v: _fold_cells(*job) for v, job in jobs.items()}
            cells = {}
            for view, (fitted, _) in self.parts.items():
                tests = {p.test for p in fitted.points} | {s.test for s in fitted.spectra}
                predicted = outcomes[view][0]
                cells[view] = (
                    [c for c in predicted if c.test not in tests],
                    [c for c in predicted if c.test in tests],
                )
            fits = {view: outcome[1] for view, outcome in outcomes.items()}
            self._cells[id(hypothesis)] = (hypothesis, cells, fits)
        return self._cells[id(hypothesis)][1]

    def gains(self, before: Scored, after: Scored) -> dict[str, float]:
        """``{view: ΔL}``: how much better ``after`` predicts each view, fitted on the others."""
        return self._delta(before, after, 0)

    def support(self, before: Scored, after: Scored) -> dict[str, float]:
        """``{view: ΔL}``: how much better ``after`` fits the other views, fitted on them."""
        return self._delta(before, after, 1)

    def _delta(self, before: Scored, after: Scored, part: int) -> dict[str, float]:
        first, second = self.cells(before), self.cells(after, extends=before)
        return {
            view: 0.5
            * (sum(c.z**2 for c in first[view][part]) - sum(c.z**2 for c in second[view][part]))
            for view in self.parts
        }

    def report(self, baseline: Scored, final: Scored) -> dict:
        """``{view: {"gap_before": G, "gap_after": G}}`` over the calibration tests."""
        first, second = self.cells(baseline), self.cells(final)
        return {
            view: {"gap_before": gap(first[view][0]), "gap_after": gap(second[view][0])}
            for view in self.parts
        }


def _with_effect(scored: Scored, name: str, effect, measurement) -> Hypothesis:
    """``scored``'s hypothesis with ``effect`` added: its parameters start at their nulls,
    the effects already accepted at their fitted values."""
    current = scored.hypothesis

    options = measurement.effects.get(name, {})
    effects = [*current.effects, (effect, options)]
    changed = changed_model(measurement.assembly, effects)
    targets = effect_targets(effect, options, changed)
    ranges = dict(current.ranges)
    paths = dict(current.effect_paths)
    nulls = dict(current.nulls)
    for parameter, spec in effect.parameters.items():
        key = f"{name}.{parameter}"
        ranges[key] = (spec.low, spec.high)
        paths[key] = targets[parameter]
        nulls[key] = spec.null
    return Hypothesis(
        changed,
        current.base,
        ranges,
        current.tolerances,
        effects,
        paths,
        nulls,
        measurement.assembly,
        changed.default_parameters(),
        {key: scored.full.values[key] for key in current.nulls},
        current.released,
    )


def _with_release(scored: Scored, path: str) -> Hypothesis:
    """``scored``'s hypothesis with the tolerance on ``path`` released: ranged over
    ± :data:`RELEASE_RANGE` tolerances with no prior, its null where ``scored`` left it.

    The tolerance-out-of-spec hypothesis, judged as an effect is: a calibration set
    can absorb a tolerance beyond spec that its prior holds back (blind, compression
    shims 23 % thick: the preload calibrated 57 % high, the shims' deviation +1.3 %, a
    held-out gap of 1.25; released, the shims fitted 27 % thick, the preload within
    1 % of its design value, the gap 0.32).
    """
    current = scored.hypothesis
    tolerance = current.tolerances[path]
    value = current.base[path]
    return replace(
        current,
        ranges={**current.ranges, path: _band(value, RELEASE_RANGE * tolerance)},
        tolerances={n: t for n, t in current.tolerances.items() if n != path},
        nulls={**current.nulls, path: value * (1.0 + scored.full.deviations[path])},
        starts={key: scored.full.values[key] for key in current.nulls},
        released={**current.released, path: tolerance},
    )


def _band(value: float, fraction: float) -> tuple[float, float]:
    """``value`` ± ``fraction`` of it, the lower end first."""
    ends = value * (1.0 - fraction), value * (1.0 + fraction)
    return min(ends), max(ends)


def screen(current: Scored, hypotheses: dict[str, Hypothesis], observations) -> dict:
    """Each candidate's fingerprint on the calibration cells, and which to fit in full.

    A fingerprint column is the change of the predicted cells, in units of σ, when
    one effect parameter moves from its null to a probe towards an end of its range
    (both ends when the null is inside; :func:`_probes`): a finite step, since a
    threshold effect (cavitation) has no slope at its null. The score is the share of
    the current fit's Σz² that non-negative multiples of the columns remove, a linearised,
    one-sided score test: 0 when the effect can only push the wrong way. Fitted in
    full: the :data:`SCREEN_KEEP` best effects and any candidate scoring over
    :data:`SCREEN_SCORE` (a released tolerance only so: it takes no effect's place among
    the best), never one scoring below :data:`SCREEN_FLOOR`. ``confusable`` lists the
    pairs whose best-aligned columns have |cos| > :data:`CONFUSABLE_COSINE`: the data
    barely tell them apart. Each candidate's ``start`` is the linearised best point
    (the non-negative multiples applied to the probe steps, within the range), where
    its fits start.
    """
    calibration = _part(observations, lambda use, _: use == "calibration")
    values, deviations = current.full.values, current.full.deviations
    residual = np.array([c.z for c in current.training])
    total = float(residual @ residual)
    results, columns_of = [], {}
    for name, hypothesis in hypotheses.items():
        # The effects already accepted stay at their fitted values; the new one is at its null.
        added = {k: v for k, v in hypothesis.nulls.items() if k not in current.hypothesis.nulls}
        null_cells = cells_of(hypothesis, {**values, **added}, deviations, calibration)
        columns, steps = [], []
        for key, null in hypothesis.nulls.items():
            if key in current.hypothesis.nulls:
                continue
            low, high = hypothesis.ranges[key]
            for end in (low, high):
                if abs(end - null) <= AT_BOUND * (high - low):
                    continue
                for value in _probes(null, end):
                    probe = {**values, **added, key: value}
                    try:
                        cells = cells_of(hypothesis, probe, deviations, calibration)
                    except AcausalError:
                        continue
                    columns.append(
                        [
                            (c.predicted - n.predicted) / c.sigma
                            for c, n in zip(cells, null_cells, strict=True)
                        ]
                    )
                    steps.append((key, value - null))
        matrix = np.array(columns).T if columns else np.zeros((len(residual), 0))
        explained, start = 0.0, {}
        if columns and total > 0:
            weights, remaining = nnls(matrix, residual)
            explained = max(0.0, 1.0 - remaining**2 / total)
            # The linearised best point: where the fit starts (a threshold effect has no
            # slope at its null, so a fit started there may never leave it).
            for (key, step), weight in zip(steps, weights, strict=True):
                start[key] = start.get(key, hypothesis.nulls[key]) + weight * step
            start = {
                key: float(min(max(value, hypothesis.ranges[key][0]), hypothesis.ranges[key][1]))
                for key, value in start.items()
                if value != hypothesis.nulls[key]
            }
        columns_of[name] = matrix
        results.append({"name": name, "score": explained, "columns": len(columns), "start": start})
    results.sort(key=lambda r: r["score"], reverse=True)
    best_effects = [r["name"] for r in results if not r["name"].startswith(RELEASE_PREFIX)]
    fitted = [
        r["name"]
        for r in results
        if r["score"] >= SCREEN_FLOOR
        and (r["score"] > SCREEN_SCORE or r["name"] in best_effects[:SCREEN_KEEP])
    ]
    confusable = []
    names = [r["name"] for r in results]
    for i, first in enumerate(names):
        for second in names[i + 1 :]:
            cosine = _largest_cosine(columns_of[first], columns_of[second])
            if cosine > CONFUSABLE_COSINE:
                confusable.append({"effects": [first, second], "cosine": cosine})
    return {
        "step": len(current.hypothesis.effects) + len(current.hypothesis.released) + 1,
        "candidates": results,
        "fitted": fitted,
        "confusable": confusable,
    }


def _probes(null: float, end: float) -> list[float]:
    """Where a parameter is probed between its null and a range end: halfway, and also at
    the geometric middle when the range spans two decades or more of one sign (a time
    constant from 10 µs to 5 ms: halfway would see only the slowest lags)."""
    probes = [null + 0.5 * (end - null)]
    if null * end > 0 and max(abs(end / null), abs(null / end)) >= 100.0:
        probes.append(math.copysign(math.sqrt(null * end), null))
    return probes


def _largest_cosine(first: np.ndarray, second: np.ndarray) -> float:
    """The largest |cos| between a column of ``first`` and one of ``second``."""
    best = 0.0
    for a in first.T:
        for b in second.T:
            norm = float(np.linalg.norm(a) * np.linalg.norm(b))
            if norm > 0:
                best = max(best, abs(float(a @ b)) / norm)
    return best


def _fitted(scored: Scored) -> dict:
    """A hypothesis's fit on all calibration tests, for the report."""
    return {
        "effects": [effect.name for effect, _ in scored.hypothesis.effects],
        "parameters": scored.full.values,
        "intervals_90": scored.full.intervals,
        "nuisance_percent": {k: 100 * v for k, v in scored.full.deviations.items()},
        "tolerance_out_of_spec": [
            n for n in scored.full.at_bound if n in scored.hypothesis.tolerances
        ],
        "calibration_shift_percent": _calibration_shifts(scored),
        # A calibration parameter at a range end: where a compensation shows first.
        "calibration_at_bound": [
            n for n in scored.full.at_bound if n in scored.hypothesis.calibration_set
        ],
        # Tolerances released from the nuisance set (fitted beyond their spec, if accepted).
        "released_percent": {
            path: 100.0 * (scored.full.values[path] / scored.hypothesis.base[path] - 1.0)
            for path in scored.hypothesis.released
        },
        "model_evaluations": scored.full.evaluations,
        "fold_model_evaluations": scored.fold_evaluations,
    }


def _calibration_shifts(scored: Scored) -> dict[str, float]:
    """Each calibration-set parameter's fitted value against the unit's design value [%].

    Not a verdict: the calibration set has no prior, but a large shift can stand in for
    a tolerance beyond spec that the tests do not tell apart from it (blind, compression
    shims 21 % thick: the preload calibrated 45 % high, held-out gap 0.60, and the
    shims released gained nothing).
    """
    hypothesis = scored.hypothesis
    shifts = {}
    for path in hypothesis.calibration_set:
        design = hypothesis.base.get(path, hypothesis.defaults.get(path))
        if design:
            shifts[path] = 100.0 * (scored.full.values[path] / design - 1.0)
    return shifts


def _cell_table(stages: dict[str, list[Cell]]) -> list[dict]:
    """One row per calibration cell: where it is, measured, and each stage's prediction and z."""
    rows: dict[tuple, dict] = {}
    for stage, cells in stages.items():
        for cell in cells:
            key = (cell.view, cell.test, cell.direction, cell.coordinate)
            row = rows.setdefault(
                key,
                {
                    "view": cell.view,
                    "test": cell.test,
                    "direction": cell.direction,
                    "coordinate": cell.coordinate,
                    "measured": cell.measured,
                    "sigma": cell.sigma,
                },
            )
            row[f"predicted_{stage}"] = cell.predicted
            row[f"z_{stage}"] = cell.z
    return list(rows.values())


def cycle_cells(cells: list[Cell], observations: Observations) -> list[Cell]:
    """The cycle-index view: each steady cycle's peak force of a sine record against the model's.

    The model's steady cycle predicts every cycle alike, so a residual that trends
    with the cycle number is a drift (the oil warming, gas coming out of solution)
    that no steady model explains. Derived from ``cells``' peak-force cells (the
    last cycle's): cycle k's measured peak is theirs plus its own peak's difference
    from the last cycle's (the static force cancels). Not fitted: the last cycle
    is already a force-velocity cell.
    """
    records = {(p.test, p.direction): p for p in observations.points if len(p.cycles) > 1}
    derived = []
    for cell in cells:
        point = records.get((cell.test, cell.direction))
        if cell.view != "force_velocity" or point is None:
            continue
        last = point.cycles[-1].peak_force(cell.direction)
        derived += [
            replace(
                cell,
                view="cycle_index",
                coordinate=float(number),
                measured=cell.measured + cycle.peak_force(cell.direction) - last,
            )
            for number, cycle in enumerate(point.cycles, start=1)
        ]
    return derived


def drift(cells: list[Cell]) -> list[dict]:
    """Per sine record and direction of the cycle-index cells: the z trend over the cycles.

    ``drift_z`` is the least-squares slope of z against the cycle number over its
    standard error for unit-variance z (|drift_z| > 3: a drift well above the
    noise); ``percent_per_cycle`` the slope of the measured peak in % of its mean.
    """
    groups: dict[tuple, list[Cell]] = {}
    for cell in cells:
        groups.setdefault((cell.condition, cell.direction), []).append(cell)
    trends = []
    for (condition, direction), members in groups.items():
        if len(members) < 3:
            continue
        number = np.array([c.coordinate for c in members])
        centred = number - number.mean()
        slope = float(centred @ np.array([c.z for c in members]) / (centred @ centred))
        measured = np.array([c.measured for c in members])
        trends.append(
            {
                "test": condition,
                "direction": direction,
                "cycles": len(members),
                "drift_z": slope * float(np.sqrt(centred @ centred)),
                "percent_per_cycle": 100.0
                * float(centred @ measured / (centred @ centred))
                / float(np.mean(np.abs(measured))),
                "regions": [region.as_dict() for region in localise(members)],
            }
        )
    return trends


def _uses(observations: Observations) -> dict[str, str]:
    """``{test: "calibration" or "validation"}``."""
    return {p.test: p.use for p in observations.points} | {
        s.test: s.use for s in observations.spectra
    }


def _tolerances(measurement, model, ranges) -> dict[str, float]:
    """The nuisance set ``{path or gain: fraction}``; a calibrated parameter is not also a nuisance."""
    tolerances = {}
    for path, percent in measurement.tolerances.items():
        if path not in model.parameter_names:
            raise UnknownNameError(
                f"tolerances: no parameter '{path}' in {model.metadata['title']}",
                measurement.location,
                hint=did_you_mean(path, model.parameter_names, "parameters"),
            )
        if path not in ranges and percent > 0:
            tolerances[path] = percent / 100.0
    for key, percent in measurement.gains.items():
        if percent > 0:
            tolerances[GAIN_PATHS[key]] = percent / 100.0
    return tolerances


def _judge(before: Scored, after: Scored, threshold: float) -> dict:
    """Whether ``after`` (one more effect) passes the acceptance rules against ``before``.

    The held-out ΔL is judged over the dispersion φ = max(1, G²) of ``after``'s held-out
    cells (quasi-likelihood, as QAIC does): where the cells scatter more than their σ says
    (σ understated, or a held-out velocity extrapolated by a loosely pinned calibration
    set), ΔL scatters as much more, with or without an effect. Blind null set, 1.5 dB
    PSD spread: the calibrated baseline's held-out gap 1.43 (nominal 1.02), rig compliance
    gained ΔL 3.0 at a gap of 1.38, evidence 1.6.
    """
    delta_nll = 0.5 * (before.chi_square(before.heldout) - after.chi_square(after.heldout))
    dispersion = max(1.0, after.heldout_gap**2)
    evidence = delta_nll / dispersion
    added = len(after.hypothesis.ranges) - len(before.hypothesis.ranges)
    count = len(after.training)
    # The priors count: an effect that brings the nuisance back within tolerance gains.
    delta_bic = (before.objective - after.objective) - added * math.log(max(count, 2))
    released = after.hypothesis.released
    effect_at_bound = [
        n for n in after.full.at_bound if n in after.hypothesis.effect_paths or n in released
    ]
    added_names = [n for n in after.hypothesis.nulls if n not in before.hypothesis.nulls]
    # The added effect must be told apart from its null: its interval must exclude it; a
    # released tolerance's, the whole band of its spec.
    null_inside = [
        name
        for name in added_names
        if name not in released
        and after.full.intervals[name][0]
        <= after.hypothesis.nulls[name]
        <= after.full.intervals[name][1]
    ]
    within_spec = [
        name
        for name in added_names
        if name in released
        and after.full.intervals[name][0] <= after.hypothesis.spec(name)[1]
        and after.full.intervals[name][1] >= after.hypothesis.spec(name)[0]
    ]
    return {
        "delta_nll": delta_nll,
        "dispersion": dispersion,
        "evidence": evidence,
        "delta_bic": delta_bic,
        "accepted": evidence > threshold
        and delta_bic > 0
        and not effect_at_bound
        and not null_inside
        and not within_spec,
        "at_bound": effect_at_bound,
        "null_in_interval": null_inside,
        "within_spec": within_spec,
    }


def _judge_across_views(
    gains: dict[str, float], support: dict[str, float], threshold, delta_nll
) -> dict:
    """Fitted on the other views, the effect must not predict any view worse than by all
    it gains held out (``delta_nll``, and at least τ), where those views support it (it
    gains > τ on them).

    A loss beyond the held-out gain: the effect explains each view with parameters the
    other contradicts, a compensation (on a unit with a hidden 40 Hz valve, aeration
    added to mount friction gained 29 held out and, fitted on the spectrum, cost the
    peak forces 2,763). A smaller loss: parameters one view pins loosely, of an effect
    whose model is not the unit's own (hidden gas pockets, candidate aeration: 315
    gained, 85 lost on the spectrum fitted on the peak forces, which gained only 10).
    Where the fitted views gain nothing, nothing pins the parameters: a lost charge
    fitted on a 5 s spectrum the baseline already met (gap 0.18) went to its range end
    for a sliver of spectrum and spoilt the peak forces, which tested the spectrum's
    silence.
    """
    bar = max(threshold, delta_nll)
    worse = [view for view, gain in gains.items() if gain < -bar and support[view] > threshold]
    return {
        "cross_view_delta_nll": gains,
        "cross_view_support_delta_nll": support,
        "cross_view_worse": worse,
        "accepted": not worse,
    }


def _report(measurement, observations, nominal, baseline, final, accepted, tried, seconds) -> dict:
    gap_before, gap_after = baseline.heldout_gap, final.heldout_gap
    effect_names = [n for n, _ in accepted if not n.startswith(RELEASE_PREFIX)]
    # At its bound once the effects explain what they do, or released and fitted beyond spec.
    out_of_spec = [n for n in final.full.at_bound if n in final.hypothesis.tolerances]
    out_of_spec += list(final.hypothesis.released)
    if effect_names:
        status = "explained" if gap_after <= GAP_AT_NOISE else "partly_explained"
    elif out_of_spec:
        status = "tolerance_out_of_spec"
    elif gap_before <= GAP_AT_NOISE:
        status = "no_effect_needed"
    else:
        status = "unexplained"
    effects = []
    for name, scored, judgement, step in tried:
        previous = accepted[step - 1][1] if step else baseline
        entry = {
            "name": name,
            "kind": "tolerance" if name.startswith(RELEASE_PREFIX) else "effect",
            "step": step + 1,
            "accepted": False,
            "fitted": scored is not None,
        }
        if scored is None:
            # Screened out, or its model failed: no held-out score.
            entry.update(heldout_gap=None, shrink=None, parameters={})
            entry.update({k: v for k, v in judgement.items() if k != "accepted"})
        else:
            added = [key for key in scored.hypothesis.nulls if key not in previous.hypothesis.nulls]
            if entry["kind"] == "tolerance":
                (path,) = added
                entry["spec"] = scored.hypothesis.spec(path)
            entry.update(
                heldout_gap=scored.heldout_gap,
                shrink=previous.heldout_gap / scored.heldout_gap,
                delta_nll=judgement["delta_nll"],
                dispersion=judgement["dispersion"],
                evidence=judgement["evidence"],
                delta_bic=judgement["delta_bic"],
                at_bound=judgement["at_bound"],
                null_in_interval=judgement["null_in_interval"],
                within_spec=judgement["within_spec"],
                # Checked only for a candidate passing the other rules, best ΔL first.
                cross_view_delta_nll=judgement.get("cross_view_delta_nll"),
                cross_view_support_delta_nll=judgement.get("cross_view_support_delta_nll"),
                cross_view_worse=judgement.get("cross_view_worse", []),
                parameters={key: scored.full.values[key] for key in added},
                intervals_90={key: scored.full.intervals[key] for key in added},
                accepted=any(scored is a for _, a in accepted),
                # The cost model, as for the baseline: the full fit's and the fold fits'.
                model_evaluations=scored.full.evaluations,
                fold_model_evaluations=scored.fold_evaluations,
                fixed_regions=[
                    r.as_dict() for r in fixed_regions(previous.heldout, scored.heldout)
                ],
            )
        effects.append(entry)
    stages = {"nominal": nominal, "calibrated": baseline.heldout, "explained": final.heldout}
    stages = {name: cells + cycle_cells(cells, observations) for name, cells in stages.items()}
    return {
        "measurement": str(measurement.path),
        "gap_nominal": gap(nominal),
        # Held out, the calibrated baseline predicts worse than the nominal model: the
        # data do not support the calibration and nuisance sets (too few conditions).
        "calibration_overfits": gap_before > gap(nominal),
        "gap_before": gap_before,
        "gap_after": gap_after,
        "shrink": gap_before / gap_after,
        "closed_share": closed_share(gap_before, gap_after),
        "validation_gap_before": gap(baseline.validation) if baseline.validation else None,
        "validation_gap_after": gap(final.validation) if final.validation else None,
        "localisation": [region.as_dict() for region in localise(nominal)],
        "localisation_after_calibration": [
            region.as_dict() for region in localise(baseline.heldout)
        ],
        "localisation_after": [region.as_dict() for region in localise(final.heldout)],
        # The calibrated baseline's peak forces cycle by cycle (sine records only).
        "cycle_index": drift(cycle_cells(baseline.heldout, observations)),
        "folds": len(folds_of(observations)),
        "baseline": _fitted(baseline),
        "final": _fitted(final),
        "effects": effects,
        "verdict": {
            "status": status,
            "accepted": effect_names,
            "out_of_spec": out_of_spec,
        },
        "cells": _cell_table(stages),
        "seconds": seconds,
    }
