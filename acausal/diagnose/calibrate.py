"""Calibration: fit uncertain parameters to a measurement set by bounded least squares.

Observations:

* force points, from ``fv_points`` tests and from ``fv`` time series (the peak of
  |force − static force| over each half-cycle of the record's last cycle, as the
  ``fv`` procedure reads the model; the static force is the test's
  ``static_force`` or else the model's); each is compared with the model's ``fv``
  force at the same peak velocity and stroke amplitude (``fv_points``: the
  procedure's 25 mm). Residual (predicted − measured)/σ with σ the point's
  ``std`` [N] or ``repeatability.force_percent`` of the measured force;
* spectra, from ``nvh`` records: the measured acceleration's PSD through the
  ``nvh`` procedure's own read-out against the model's ``psd_dB``; residual
  (predicted − measured) dB / ``repeatability.psd_dB``;
* loops (the diagnosis asks for them, :class:`Loop`), from ``fv`` time series:
  the shape of the last cycle (mean force per stroke-phase sector over their RMS)
  against the model's last cycle of the same run as its peak forces.

The fit is :func:`scipy.optimize.least_squares` (trust-region reflective) over the
parameters scaled to [0, 1] on their calibration ranges, from the unit's own
values (clipped into the ranges). Scores use the paper's metric
fit = 100·(1 − |measured − predicted|/predicted) [%].

Before any fit, a range given as ``PATH=MIN:MAX`` must lie within the parameter's
validity bounds (refused, not clipped: a fit pressed against a clipped end would
read as a finding), and the set's forces and strokes must be within a factor 30 of
the model's at the unit's nominal values (:mod:`acausal.diagnose.plausibility`:
a set in kN or mm is refused, naming the unit).

Out of sample: (a) *alternate points*, a second fit on the calibration force
points at the even-indexed velocities of each direction (0.13, 0.39, 1.05 m/s of
the paper's six), scored on the odd-indexed ones; (b) *validation* tests
(``use: validation``), never fitted, scored with the main fit's parameters.
"""

from __future__ import annotations

import math
import time as clock
import weakref
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from acausal import load
from acausal.diagnose.measurements import MeasurementSet, load_measurement_set
from acausal.diagnose.plausibility import check_units
from acausal.errors import AcausalError, InputDataError, Location, UnknownNameError, did_you_mean
from acausal.procedures import run_procedure, signals
from acausal.procedures.force_velocity import (
    DIRECTIONS,
    STROKE_AMPLITUDE,
    force_velocity,
    static_force,
)

# Each model fv run corrects its command until the peak velocity is within this
# fraction of the target: tighter than the procedure's 1 %, so that a parameter
# step of a finite-difference Jacobian never jumps to another correction count.
VELOCITY_TOLERANCE = 0.002
DIFFERENCE_STEP = 1e-2  # of each calibration range
#: Least-squares function evaluations per calibration fit (max_nfev).
MAX_CALIBRATION_EVALUATIONS = 200
AT_BOUND = 1e-3  # a fitted value this close to a range end (of its width) is "at a bound"
REPEATED_CYCLES = 3  # steady cycles from which a loop's repeatability is estimated
STEADY_CYCLE_VELOCITY = 0.05  # a cycle whose peak velocities are within this of the last's
RUNS_KEPT = 64  # procedure runs remembered per model (:func:`_run_once`)


class CalibrationError(AcausalError):
    """The fit failed: a model run at a trial point, or the solver itself."""

    kind = "calibration"


@dataclass
class ForcePoint:
    """One measured peak force and what the model must be run at to predict it."""

    test: str
    use: str
    velocity: float
    direction: str
    amplitude: float
    measured: float | None  # [N]; None: read from ``cycle`` with the model's static force
    std: float | None  # [N], else the repeatability fraction of the measured force
    cycle: signals.Cycle | None = None
    cycles: tuple = ()  # every full cycle of a time-series test, oldest first (its last: cycle)

    def measured_force(self, model_static_force: float) -> float:
        if self.measured is not None:
            return self.measured
        return self.cycle.peak_force(self.direction, model_static_force)


@dataclass
class Spectrum:
    """A measured acceleration PSD at the ``nvh`` read-out frequencies [dB]."""

    test: str
    use: str
    measured: np.ndarray
    options: dict  # for the model's nvh run (``duration``)


@dataclass
class Loop:
    """A measured force–displacement loop's shape: the mean force per stroke-phase sector.

    The sectors are :func:`acausal.procedures.signals.loop_sectors`' of the last
    cycle, over their root mean square (:func:`~acausal.procedures.signals.loop_shape`):
    the peak forces carry the level, the loop its shape, which no force gain
    changes; the model's loop is read out the same way. σ (one for the loop's
    sectors) is the spread of the shape over the record's steady cycles, pooled
    over the sectors, where there are :data:`REPEATED_CYCLES` or more; never below
    half the declared force repeatability (a sector mean averages many samples, a
    peak is one).
    """

    test: str
    use: str
    velocity: float
    amplitude: float
    frequency: float
    cycles: tuple  # the steady full cycles, oldest first
    static: float | None  # the measured static force [N]; None: the model's

    def _shape(self, cycle, model_static: float) -> np.ndarray:
        static = model_static if self.static is None else self.static
        return signals.loop_shape(signals.loop_sectors(cycle, self.frequency, static))

    def measured(self, model_static: float) -> np.ndarray:
        return self._shape(self.cycles[-1], model_static)

    def sigma(self, force_fraction: float, model_static: float) -> np.ndarray:
        floor = 0.5 * force_fraction
        if len(self.cycles) < REPEATED_CYCLES:
            return np.full(signals.LOOP_SECTORS, floor)
        shapes = [self._shape(cycle, model_static) for cycle in self.cycles]
        pooled = float(np.sqrt(np.mean(np.var(shapes, axis=0, ddof=1))))
        return np.full(signals.LOOP_SECTORS, max(pooled, floor))


@dataclass
class Observations:
    """Everything a model evaluation is compared with."""

    points: list[ForcePoint]
    spectra: list[Spectrum]
    force_fraction: float  # repeatability.force_percent / 100
    psd_dB: float
    loops: list[Loop] = field(default_factory=list)

    def select(self, points=None, spectra=None, loops=None) -> Observations:
        return Observations(
            self.points if points is None else points,
            self.spectra if spectra is None else spectra,
            self.force_fraction,
            self.psd_dB,
            self.loops if loops is None else loops,
        )


def observations_of(measurement, loops: bool = False) -> Observations:
    """The force points and spectra of every test of a :class:`MeasurementSet`.

    With ``loops``, each time-series ``fv`` test also gives its :class:`Loop`.
    """
    points, spectra, loop_list = [], [], []
    for test in measurement.tests:
        if test.procedure == "fv_points":
            data = test.data
            std = data.std
            for row, (velocity, direction, force) in enumerate(
                zip(data.velocity, data.direction, data.force, strict=True)
            ):
                points.append(
                    ForcePoint(
                        test.file,
                        test.use,
                        float(velocity),
                        str(direction),
                        STROKE_AMPLITUDE,
                        float(force),
                        None if std is None else float(std[row]),
                    )
                )
        elif test.procedure == "fv":
            points += _time_series_points(test)
            if loops:
                point = points[-1]
                frequency = point.velocity / (2.0 * math.pi * point.amplitude)
                static = test.options.get("static_force")
                loop_list.append(
                    Loop(
                        test.file,
                        test.use,
                        point.velocity,
                        point.amplitude,
                        frequency,
                        point.cycles,
                        static,
                    )
                )
        else:
            spectra.append(_spectrum(test))
    return Observations(
        points,
        spectra,
        measurement.repeatability["force_percent"] / 100.0,
        measurement.repeatability["psd_dB"],
        loop_list,
    )


def _spectrum(test) -> Spectrum:
    """The PSD of a measured nvh record, read out like the model's (same Welch settings)."""
    # deferred: procedures.nvh imports the simulator (numba, scipy); acausal --help imports this
    from acausal.procedures.nvh import psd_read_out, shortest_record

    record = test.data
    time = record.table["time"]
    shortest = shortest_record(record.sample_rate)
    if time[-1] - time[0] < shortest:
        raise InputDataError(
            f"{test.file}: the record lasts {time[-1] - time[0]:g} s; the nvh read-out drops "
            f"the first second and needs a 512-sample segment after it ({shortest:g} s)",
            test.location,
        )
    measured = psd_read_out(record.table["acceleration"], record.sample_rate)
    return Spectrum(test.file, test.use, measured, dict(test.options))


def _time_series_points(test) -> list[ForcePoint]:
    """The rebound and compression peaks of a measured sine record, as the fv procedure reads them."""
    record, table = test.data, test.data.table
    velocity_target = test.options["peak_velocity"]
    amplitude = test.options.get("amplitude", STROKE_AMPLITUDE)
    frequency = velocity_target / (2.0 * math.pi * amplitude)
    time = table["time"]
    if time[-1] - time[0] < 1.0 / frequency:
        raise InputDataError(
            f"{test.file}: the record lasts {time[-1] - time[0]:g} s, less than one cycle "
            f"({1.0 / frequency:g} s at {velocity_target:g} m/s and amplitude {amplitude:g} m)",
            test.location,
            hint="check peak_velocity and amplitude of the test",
        )
    velocity = signals.central_difference(table["displacement"], record.sample_rate)
    cycles = signals.full_cycles(time, table["displacement"], velocity, frequency, table["force"])
    cycle = cycles[-1]
    # Steady cycles only: a faded-in start (peak velocity off by over 5 %) is not a repeat.
    last = signals.peak_velocities(cycle)
    steady = tuple(
        c
        for c in cycles
        if all(
            abs(v - last[d]) <= STEADY_CYCLE_VELOCITY * last[d]
            for d, v in signals.peak_velocities(c).items()
        )
    )
    static = test.options.get("static_force")
    points = []
    for direction in DIRECTIONS:
        if not getattr(cycle, direction).any():
            raise InputDataError(
                f"{test.file}: the last cycle has no {direction} half (velocity never "
                f"{'positive' if direction == 'rebound' else 'negative'})",
                test.location,
            )
        point = ForcePoint(
            test.file, test.use, velocity_target, direction, amplitude, None, None, cycle, steady
        )
        if static is not None:
            point.measured = point.measured_force(static)
        points.append(point)
    return points


@dataclass
class Evaluation:
    """One model evaluation against a set of observations."""

    measured: np.ndarray  # [N], per force point
    predicted: np.ndarray  # [N], per force point
    sigma: np.ndarray  # [N], per force point
    spectra: list[np.ndarray]  # predicted psd_dB per spectrum
    # Per loop: (measured, predicted, σ) shapes (sector means over their RMS).
    loops: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=list)

    def residuals(self, observations: Observations) -> np.ndarray:
        parts = [(self.predicted - self.measured) / self.sigma]
        for spectrum, predicted in zip(observations.spectra, self.spectra, strict=True):
            parts.append((predicted - spectrum.measured) / observations.psd_dB)
        parts += [(predicted - measured) / sigma for measured, predicted, sigma in self.loops]
        return np.concatenate(parts) if parts else np.zeros(0)


#: Each model's latest procedure runs, by what they were run with (a weak key: a model
#: no longer used takes its runs with it).
_RUNS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _run_once(model, key: tuple, run, *arguments, **options):
    """``run(model, *arguments, **options)``, or its result when ``model`` ran with ``key``
    among its last :data:`RUNS_KEPT` runs.

    A finite-difference column that moves only a gain changes no model parameter:
    its spectra (and, for the force gain, its sine runs) are the point's own.
    """
    runs = _RUNS.setdefault(model, OrderedDict())
    if key in runs:
        runs.move_to_end(key)
        return runs[key]
    result = runs[key] = run(model, *arguments, **options)
    while len(runs) > RUNS_KEPT:
        runs.popitem(last=False)
    return result


def evaluate(model, parameters: dict, observations: Observations) -> Evaluation:
    """Run the model's ``fv`` (per stroke amplitude) and ``nvh`` once for all observations."""
    points, loops = observations.points, observations.loops
    setting = tuple(sorted(parameters.items()))
    predicted = np.zeros(len(points))
    model_loops: dict[tuple[float, float], np.ndarray] = {}
    for amplitude in sorted({p.amplitude for p in points} | {loop.amplitude for loop in loops}):
        indices = [i for i, p in enumerate(points) if p.amplitude == amplitude]
        looped = [loop.velocity for loop in loops if loop.amplitude == amplitude]
        velocities = tuple(sorted({points[i].velocity for i in indices} | set(looped)))
        result = _run_once(
            model,
            ("fv", amplitude, velocities, setting),
            force_velocity,
            parameters,
            velocities,
            stroke_amplitude=amplitude,
            tolerance=VELOCITY_TOLERANCE,
        )
        for i in indices:
            point = result.points[velocities.index(points[i].velocity)]
            predicted[i] = point.force[points[i].direction]
        for point in result.points:
            if point.target_velocity in looped:
                # The evaluated cycle is the whole of point.time: last_cycle keeps it all.
                velocity = np.gradient(point.stroke, point.time)
                cycle = signals.last_cycle(
                    point.time, point.stroke, velocity, point.frequency, point.loop_force
                )
                model_loops[amplitude, point.target_velocity] = signals.loop_shape(
                    signals.loop_sectors(cycle, point.frequency)
                )
    # The model's static force: only where a record gives none of its own.
    needs_static = any(p.measured is None for p in points) or any(
        loop.static is None for loop in loops
    )
    model_static = (
        _run_once(model, ("static", setting), static_force, parameters) if needs_static else 0.0
    )
    measured = np.array([p.measured_force(model_static) for p in points])
    sigma = np.array(
        [
            p.std if p.std is not None else observations.force_fraction * force
            for p, force in zip(points, measured, strict=True)
        ]
    )
    runs: dict[tuple, np.ndarray] = {}  # one nvh run per distinct set of options
    for spectrum in observations.spectra:
        key = tuple(sorted(spectrum.options.items()))
        if key not in runs:
            table = _run_once(
                model,
                ("nvh", key, setting),
                run_procedure,
                "nvh",
                parameters=parameters,
                **spectrum.options,
            )
            runs[key] = np.array(table["psd_dB"])
    spectra = [runs[tuple(sorted(s.options.items()))] for s in observations.spectra]
    compared = [
        (
            loop.measured(model_static),
            model_loops[loop.amplitude, loop.velocity],
            loop.sigma(observations.force_fraction, model_static),
        )
        for loop in loops
    ]
    return Evaluation(measured, predicted, sigma, spectra, compared)


@dataclass
class Fit:
    """The outcome of :func:`fit_parameters`."""

    parameters: dict[str, float]
    evaluations: int  # model evaluations, the finite-difference Jacobian's included
    seconds: float
    cost: float
    message: str


def peak_forces_at(model, parameters: dict, observations: Observations) -> Evaluation:
    """The model's peak forces at ``parameters``, spectra and loops left out (the unit check's).

    The runs are remembered by their inputs, so a fit's first evaluation at the same
    point reuses them.
    """
    return evaluate(model, parameters, observations.select(spectra=[], loops=[]))


def fit_parameters(
    model,
    base: dict[str, float],
    ranges: dict[str, tuple[float, float]],
    observations: Observations,
    where: Location,
    max_evaluations: int = MAX_CALIBRATION_EVALUATIONS,
) -> Fit:
    """Least squares over ``ranges`` (scaled to [0, 1]) from ``base``'s values, clipped in range.

    Raises
    ------
    CalibrationError
        If a model run fails at a trial point (the message names the values) or the
        solver does not converge within ``max_evaluations`` function evaluations.
    """
    # deferred: scipy loads only for a fit; acausal --help imports this module (cli.calibrate)
    from scipy.optimize import least_squares

    names = list(ranges)
    low = np.array([ranges[name][0] for name in names])
    width = np.array([ranges[name][1] for name in names]) - low
    start = start_values(model, base, ranges)
    scaled_start = (np.array([start[name] for name in names]) - low) / width

    def values(scaled) -> dict[str, float]:
        return {name: float(v) for name, v in zip(names, low + width * scaled, strict=True)}

    runs = []

    def residuals(scaled):
        trial = values(scaled)
        runs.append(trial)
        try:
            return evaluate(model, {**base, **trial}, observations).residuals(observations)
        except AcausalError as error:
            shown = ", ".join(f"{name} = {value:.6g}" for name, value in trial.items())
            raise CalibrationError(
                f"the model run failed at {shown}: {error}",
                where,
                hint="narrow the calibration ranges around values the model runs at",
            ) from None

    began = clock.perf_counter()
    try:
        result = least_squares(
            residuals,
            scaled_start,
            bounds=(0.0, 1.0),
            method="trf",
            diff_step=DIFFERENCE_STEP,
            max_nfev=max_evaluations,
        )
    except (ValueError, np.linalg.LinAlgError) as error:
        raise CalibrationError(f"the least-squares solver failed: {error}", where) from None
    if result.status <= 0:
        raise CalibrationError(
            f"the fit did not converge: {result.message}",
            where,
            hint="raise --max-evaluations, or calibrate fewer parameters",
        )
    return Fit(
        values(result.x),
        len(runs),
        clock.perf_counter() - began,
        float(result.cost),
        str(result.message),
    )


def start_values(model, base: dict, ranges: dict) -> dict[str, float]:
    """Where a fit starts: the unit's value of each parameter (else its default), clipped in range."""
    defaults = model.default_parameters()
    return {
        name: min(max(base.get(name, defaults[name]), low), high)
        for name, (low, high) in ranges.items()
    }


def alternate_split(points: list[ForcePoint]) -> tuple[list[ForcePoint], list[ForcePoint]]:
    """Per direction, the points at even-indexed velocities (ascending) and those at odd ones."""
    train, held_out = [], []
    for direction in DIRECTIONS:
        velocities = sorted({p.velocity for p in points if p.direction == direction})
        for point in points:
            if point.direction == direction:
                even = velocities.index(point.velocity) % 2 == 0
                (train if even else held_out).append(point)
    return train, held_out


def fit_percent(measured: float, predicted: float) -> float:
    """The paper's metric: 100·(1 − |measured − predicted| / predicted)."""
    return 100.0 * (1.0 - abs(measured - predicted) / predicted)


def comparison(points: list[ForcePoint], evaluation: Evaluation, indices) -> dict:
    """``{"velocity", "measured", "predicted", "fit_percent"}`` per direction and the mean fits."""
    table = {key: {d: [] for d in DIRECTIONS} for key in ("velocity", "measured", "predicted")}
    table["fit_percent"] = {d: [] for d in DIRECTIONS}
    order = sorted(indices, key=lambda i: (points[i].velocity, points[i].test))
    for i in order:
        direction = points[i].direction
        measured, predicted = float(evaluation.measured[i]), float(evaluation.predicted[i])
        table["velocity"][direction].append(points[i].velocity)
        table["measured"][direction].append(measured)
        table["predicted"][direction].append(predicted)
        table["fit_percent"][direction].append(fit_percent(measured, predicted))
    table["mean_fit_percent"] = {
        d: (float(np.mean(fits)) if fits else None) for d, fits in table["fit_percent"].items()
    }
    return table


def resolve_ranges(model, requested: list[str] | None, where: Location) -> dict:
    """``{path: (min, max)}``: the requested paths (``PATH`` or ``PATH=MIN:MAX``) or the declared set."""
    declared = {
        path: (limits["min"], limits["max"])
        for path, limits in model.metadata.get("calibration", {}).items()
    }
    if not requested:
        if not declared:
            raise InputDataError(
                f"{model.metadata['title']} declares no calibration block",
                where,
                hint="add calibration: {parameter path: {min: ..., max: ...}} to the assembly, "
                "or pass --parameters PATH=MIN:MAX,...",
            )
        return declared
    ranges = {}
    for item in requested:
        path, separator, limits = item.partition("=")
        path = path.strip()
        if path not in model.parameter_names:
            raise UnknownNameError(
                f"--parameters: no parameter '{path}' in {model.metadata['title']}",
                hint=did_you_mean(path, model.parameter_names, "parameters"),
            )
        if separator:
            ranges[path] = _given_range(model, item, path, limits)
        elif path in declared:
            ranges[path] = declared[path]
        else:
            raise InputDataError(
                f"--parameters: '{path}' has no calibration range in {model.metadata['title']}",
                hint=f"write {path}=MIN:MAX, or declare it in the assembly's calibration block",
            )
    return ranges


def _given_range(model, item: str, path: str, limits: str) -> tuple[float, float]:
    """``MIN:MAX`` of ``--parameters PATH=MIN:MAX``, finite, ordered and inside ``path``'s bounds.

    A range that leaves the component's validity bounds is refused, not clipped: a
    fit pressed against a clipped end would look like a finding, and the user meant
    a range the model cannot take.
    """
    low, colon, high = (text.strip() for text in limits.partition(":"))
    try:
        minimum, maximum = float(low), float(high)
    except ValueError:
        raise InputDataError(f"--parameters '{item}' must read PATH=MIN:MAX with numbers") from None
    if not (colon and math.isfinite(minimum) and math.isfinite(maximum) and minimum < maximum):
        raise InputDataError(f"--parameters '{item}': need finite MIN < MAX as PATH=MIN:MAX")
    declared = model.metadata["parameters"][model.parameter_names.index(path)]
    lower, upper = declared["bounds"]
    if (lower is not None and minimum < lower) or (upper is not None and maximum > upper):
        inside = (
            (max(minimum, lower) if lower is not None else minimum),
            (min(maximum, upper) if upper is not None else maximum),
        )
        hint = (
            f"use {path}={inside[0]:g}:{inside[1]:g}"
            if inside[0] < inside[1]
            else "choose a range inside the bounds"
        )
        raise InputDataError(
            f"--parameters '{item}': the range leaves the validity bounds of '{path}' "
            f"[{'-inf' if lower is None else f'{lower:g}'}, {'inf' if upper is None else f'{upper:g}'}] "
            f"{declared['unit']}",
            hint=hint,
        )
    return minimum, maximum


def calibrate(
    measurement,
    parameters: list[str] | None = None,
    max_evaluations: int = MAX_CALIBRATION_EVALUATIONS,
    model=None,
) -> dict:
    """Calibrate a measurement set's model; return the report (the ``--json`` object).

    Parameters
    ----------
    measurement:
        A :class:`~acausal.diagnose.measurements.MeasurementSet` or its folder.
    parameters:
        Paths to fit, each ``PATH`` (range from the assembly's ``calibration:``
        block) or ``PATH=MIN:MAX``; default: the whole declared block.
    max_evaluations:
        Least-squares function evaluations allowed per fit (``max_nfev``; the
        finite differences of the Jacobian come on top).
    model:
        The compiled assembly, if already at hand (default: compile the set's).

    Returns
    -------
    dict
        ``parameters``, ``fit_percent``, ``mean_fit_percent``, ``velocity``,
        ``measured``, ``predicted``, ``out_of_sample``, ``spectra``, ``start``,
        ``at_bound``, ``ranges``, ``solver``, ``conditions`` (the layout is in the
        README).
    """
    if not isinstance(measurement, MeasurementSet):
        measurement = load_measurement_set(measurement)
    where = measurement.location
    if model is None:
        model = load(measurement.assembly).compile()
    base = measurement.base_parameters(model)
    model.parameter_vector(base)  # a bad value fails here, before any fit
    ranges = resolve_ranges(model, parameters, where)
    observations = observations_of(measurement)
    check_units(observations, peak_forces_at(model, base, observations), where)
    calibration = [p for p in observations.points if p.use == "calibration"]
    fitted_spectra = [s for s in observations.spectra if s.use == "calibration"]
    if not calibration and not fitted_spectra:
        raise InputDataError("no test to calibrate on: every test is marked use: validation", where)
    main = fit_parameters(
        model,
        base,
        ranges,
        observations.select(calibration, fitted_spectra),
        where,
        max_evaluations,
    )
    final = evaluate(model, {**base, **main.parameters}, observations)
    points = observations.points
    report = {
        "parameters": main.parameters,
        **comparison(points, final, [i for i, p in enumerate(points) if p.use == "calibration"]),
        "spectra": _spectra_report(observations, final),
        "out_of_sample": {
            "alternate_points": _alternate(
                model, base, ranges, observations, where, max_evaluations
            ),
            "validation": _validation(points, final),
        },
        "start": start_values(model, base, ranges),
        "at_bound": [
            name
            for name, value in main.parameters.items()
            if min(value - ranges[name][0], ranges[name][1] - value)
            <= AT_BOUND * (ranges[name][1] - ranges[name][0])
        ],
        "ranges": {name: {"min": low, "max": high} for name, (low, high) in ranges.items()},
        "solver": {
            "evaluations": main.evaluations,
            "seconds": main.seconds,
            "cost": main.cost,
            "message": main.message,
        },
        "conditions": measurement.conditions,
    }
    return report


def _alternate(model, base, ranges, observations: Observations, where, max_evaluations):
    """Fit on alternate velocity points, score the others; None when no velocity is held out."""
    calibration = [p for p in observations.points if p.use == "calibration"]
    train, held_out = alternate_split(calibration)
    if not train or not held_out:
        return None
    fitted_spectra = [s for s in observations.spectra if s.use == "calibration"]
    fit = fit_parameters(
        model, base, ranges, observations.select(train, fitted_spectra), where, max_evaluations
    )
    held = observations.select(held_out, [])
    evaluation = evaluate(model, {**base, **fit.parameters}, held)
    return {
        "parameters": fit.parameters,
        **comparison(held_out, evaluation, range(len(held_out))),
        "solver": {"evaluations": fit.evaluations, "seconds": fit.seconds},
    }


def _validation(points: list[ForcePoint], evaluation: Evaluation) -> dict:
    """Each validation test's comparison at the main fit's parameters."""
    files = dict.fromkeys(p.test for p in points if p.use == "validation")
    return {
        file: comparison(points, evaluation, [i for i, p in enumerate(points) if p.test == file])
        for file in files
    }


def _spectra_report(observations: Observations, evaluation: Evaluation) -> dict:
    # deferred: procedures.nvh imports the simulator (numba, scipy), as in _spectrum
    from acausal.procedures.nvh import READ_OUT_FREQUENCIES

    report = {}
    for spectrum, predicted in zip(observations.spectra, evaluation.spectra, strict=True):
        difference = predicted - spectrum.measured
        report[spectrum.test] = {
            "use": spectrum.use,
            "frequency": list(READ_OUT_FREQUENCIES),
            "residual_dB": [float(v) for v in difference],
            "rms_dB": float(np.sqrt(np.mean(difference**2))),
        }
    return report
