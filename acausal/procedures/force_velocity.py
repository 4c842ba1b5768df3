"""Force–velocity programme: sine strokes at target peak velocities.

For each target peak velocity v the command is x = X·sin(2π·f·t) with X = 25 mm
and f = v / (2π·X), faded in over the first cycle from mid-stroke at rest, run
for ``cycles`` cycles (at least two); the last cycle is evaluated. The command
amplitude is corrected until the achieved peak velocity, from the ``stroke``
output differentiated by central differences on the sample grid, is within
``tolerance`` (1 %) of v. The achieved peak velocity is the mean of the rebound
and compression peaks; ``both_directions=True`` requires each within 1 % (a real
rig can be asymmetric by a few per cent and then never converges). Both
directions' peaks are reported under ``achieved_velocity``.

Static (gas) force: the load-cell force at rest at mid-stroke, from a run with the
command held at zero until the rig settles (``settle_time``), once per parameter set.
(Averaging the dynamic mid-stroke crossings instead would subtract half the
rebound–compression difference and make every damper look symmetric.)

Force in each direction: the largest |force − static force| over that half-cycle
(rebound = velocity > 0). The force at peak velocity is |force − static force| at
the sample of largest |velocity| in the half-cycle. Both are magnitudes [N].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from acausal.files import write_atomically
from acausal.procedures import signals

PAPER_VELOCITIES = (0.13, 0.26, 0.39, 0.52, 1.05, 1.57)
STROKE_AMPLITUDE = 0.025
DIRECTIONS = ("rebound", "compression")


@dataclass
class VelocityPoint:
    """The evaluated last cycle at one target velocity."""

    target_velocity: float
    amplitude: float
    frequency: float
    iterations: int
    achieved_velocity: dict[str, float]
    force: dict[str, float]
    force_at_peak_velocity: dict[str, float]
    static_force: float
    stroke: np.ndarray
    loop_force: np.ndarray
    time: np.ndarray
    outputs: dict[str, np.ndarray] = field(default_factory=dict)


@dataclass
class ForceVelocityResult:
    """All target velocities; :meth:`to_json` is the programme's JSON table."""

    points: list[VelocityPoint]

    def to_json(self) -> dict:
        return {
            "velocity": [p.target_velocity for p in self.points],
            "rebound": [p.force["rebound"] for p in self.points],
            "compression": [p.force["compression"] for p in self.points],
            "achieved_velocity": {
                d: [p.achieved_velocity[d] for p in self.points] for d in DIRECTIONS
            },
            "force_at_peak_velocity": {
                d: [p.force_at_peak_velocity[d] for p in self.points] for d in DIRECTIONS
            },
        }

    @property
    def loops(self) -> list[tuple[float, np.ndarray, np.ndarray]]:
        """``(target velocity, stroke [m], force − static [N])`` of each evaluated cycle."""
        return [(p.target_velocity, p.stroke, p.loop_force) for p in self.points]


def run_sine(
    model,
    amplitude: float,
    frequency: float,
    cycles: int,
    samples_per_cycle: int,
    parameters=None,
    rtol: float = 1e-6,
    force_output: str | None = "force",
):
    """Simulate one sine command; return ``(result, cycle)``, the cycle being the last full one."""
    sample_rate = samples_per_cycle * frequency
    times, command = signals.sine_command(amplitude, frequency, cycles, sample_rate)
    result = signals.drive(model, times, command, sample_rate, parameters, rtol)
    velocity = signals.central_difference(result["stroke"], sample_rate)
    force = result[force_output] if force_output else None
    return result, signals.last_cycle(result.time, result["stroke"], velocity, frequency, force)


def static_force(model, parameters=None, settle_time: float = 1.0, rtol: float = 1e-6) -> float:
    """The load-cell force at rest at mid-stroke [N]: command held at 0 for ``settle_time``.

    The mean over the last fifth of the hold, so a rig that rings a little as it
    settles from its start values does not bias it.
    """
    times = np.array([0.0, settle_time])
    result = signals.drive(model, times, np.zeros(2), 1000.0 / settle_time, parameters, rtol)
    tail = result.time >= 0.8 * settle_time
    return float(np.mean(result["force"][tail]))


@dataclass(frozen=True)
class SineProgramme:
    """The settings shared by every target velocity of one force–velocity run."""

    stroke_amplitude: float = STROKE_AMPLITUDE
    cycles: int = 3
    samples_per_cycle: int = 1000
    tolerance: float = 0.01
    max_iterations: int = 8
    rtol: float = 1e-6
    both_directions: bool = False


def evaluate_velocity(
    model,
    target_velocity: float,
    parameters,
    programme: SineProgramme,
    static: float,
    extra_outputs=(),
) -> VelocityPoint:
    """One target velocity: amplitude correction, then the force read-out of the last cycle.

    ``static`` is the static force (:func:`static_force`) subtracted from the load cell.
    """
    frequency = target_velocity / (2.0 * math.pi * programme.stroke_amplitude)

    def run(amplitude):
        return run_sine(
            model,
            amplitude,
            frequency,
            programme.cycles,
            programme.samples_per_cycle,
            parameters,
            programme.rtol,
        )

    corrected = signals.correct_amplitude(
        run,
        target_velocity,
        programme.stroke_amplitude,
        programme.tolerance,
        programme.max_iterations,
        programme.both_directions,
    )
    result, cycle = corrected.result, corrected.cycle
    relative = cycle.force - static
    forces, at_peak = {}, {}
    for direction in DIRECTIONS:
        mask = getattr(cycle, direction)
        forces[direction] = cycle.peak_force(direction, static)
        peak_index = np.nonzero(mask)[0][np.argmax(np.abs(cycle.velocity[mask]))]
        at_peak[direction] = float(abs(relative[peak_index]))
    keep = result.time >= cycle.time[0]
    return VelocityPoint(
        target_velocity=float(target_velocity),
        amplitude=corrected.amplitude,
        frequency=frequency,
        iterations=corrected.iterations,
        achieved_velocity=corrected.achieved,
        force=forces,
        force_at_peak_velocity=at_peak,
        static_force=static,
        stroke=cycle.stroke,
        loop_force=relative,
        time=cycle.time,
        outputs={name: result[name][keep] for name in extra_outputs},
    )


def force_velocity(
    model,
    parameters=None,
    velocities=PAPER_VELOCITIES,
    stroke_amplitude: float = STROKE_AMPLITUDE,
    cycles: int = 3,
    samples_per_cycle: int = 1000,
    tolerance: float = 0.01,
    max_iterations: int = 8,
    rtol: float = 1e-6,
    extra_outputs=(),
    both_directions: bool = False,
) -> ForceVelocityResult:
    """Run the force–velocity programme on a compiled model.

    Parameters
    ----------
    model:
        A compiled assembly with input ``displacement_command`` [m] and outputs
        ``force`` [N] and ``stroke`` [m] (extension positive).
    parameters:
        Parameter overrides passed to every run.
    velocities:
        Target peak velocities [m/s] (default: the paper's 0.13 … 1.57 m/s).
    stroke_amplitude:
        Nominal command amplitude X [m]; the frequency is v / (2π·X).
    cycles:
        Cycles per run (≥ 2; the first is faded in, the last is evaluated).
    samples_per_cycle:
        Output samples per cycle (the sample rate is this times the frequency).
    tolerance:
        Relative tolerance on the achieved peak velocity in each direction.
    extra_outputs:
        Further outputs to keep over the evaluated cycle (e.g. shim stresses).
    both_directions:
        Require each direction's peak velocity within ``tolerance`` (default: their mean).
    """
    signals.require_signals(model, ["force", "stroke", *extra_outputs], "fv")
    programme = SineProgramme(
        stroke_amplitude,
        cycles,
        samples_per_cycle,
        tolerance,
        max_iterations,
        rtol,
        both_directions,
    )
    static = static_force(model, parameters, rtol=rtol)  # once per parameter set
    points = [
        evaluate_velocity(model, float(v), parameters, programme, static, extra_outputs)
        for v in velocities
    ]
    return ForceVelocityResult(points)


def write_force_velocity_csv(table: dict, path) -> None:
    """Write the fv JSON table as CSV rows ``velocity,direction,force`` (atomically)."""
    lines = ["velocity,direction,force"]
    for direction in DIRECTIONS:
        for velocity, force in zip(table["velocity"], table[direction], strict=True):
            lines.append(f"{velocity!r},{direction},{force!r}")
    write_atomically(Path(path), "\n".join(lines) + "\n")
