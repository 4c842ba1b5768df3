"""Command generation, peak-velocity correction and cycle segmentation.

Everything here is plain numpy/scipy on sampled signals: no model is needed,
so each piece can be tested on synthetic data. Sign convention: extension
(rebound) is positive stroke and positive velocity.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from acausal.errors import InputDataError

DISPLACEMENT_INPUT = "displacement_command"


def drive(model, times, command, sample_rate: float, parameters=None, rtol: float = 1e-6):
    """Simulate ``model`` with its displacement command sampled as ``(times, command)``."""
    return model.simulate(
        float(times[-1]),
        parameters=parameters,
        inputs={DISPLACEMENT_INPUT: (times, command)},
        sample_rate=sample_rate,
        rtol=rtol,
    )


def require_signals(model, outputs, procedure: str, inputs=(DISPLACEMENT_INPUT,)) -> None:
    """Raise :class:`InputDataError` naming every declared signal ``procedure`` needs but lacks."""
    missing_outputs = [name for name in outputs if name not in model.outputs]
    missing_inputs = [name for name in inputs if name not in model.inputs]
    if missing_outputs or missing_inputs:
        parts = []
        if missing_outputs:
            parts.append("outputs " + ", ".join(f"'{name}'" for name in missing_outputs))
        if missing_inputs:
            parts.append("inputs " + ", ".join(f"'{name}'" for name in missing_inputs))
        title = getattr(model, "metadata", {}).get("title", "the assembly")
        raise InputDataError(
            f"procedure '{procedure}' needs {' and '.join(parts)}, which {title} does not declare",
            hint="declare them under `outputs:` / `inputs:` of the assembly",
            details={"missing_outputs": missing_outputs, "missing_inputs": missing_inputs},
        )


def raised_cosine_fade(
    count: int, sample_rate: float, fade_in: float, fade_out: float
) -> np.ndarray:
    """A window of ``count`` samples rising 0 → 1 over ``fade_in`` s and falling over ``fade_out`` s.

    The ramps are half cosines, so the window and its slope are continuous (zero
    slope at both ends of each ramp).
    """
    window = np.ones(count)
    for length, reverse in ((fade_in, False), (fade_out, True)):
        samples = min(int(round(length * sample_rate)), count)
        if samples <= 0:
            continue
        ramp = 0.5 - 0.5 * np.cos(np.pi * np.arange(samples) / samples)
        if reverse:
            window[count - samples :] *= ramp[::-1]
        else:
            window[:samples] *= ramp
    return window


def sine_command(
    amplitude: float,
    frequency: float,
    cycles: int,
    sample_rate: float,
    fade_in_cycles: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Displacement command x = amplitude·sin(2π·frequency·t)·w(t) over ``cycles`` cycles.

    ``w`` is a raised-cosine fade-in over the first ``fade_in_cycles`` cycles, so the
    command starts at rest from mid-stroke (static equilibrium) with zero velocity;
    cycles after the fade are pure sines.

    Returns
    -------
    times, values : numpy arrays on the grid ``k / sample_rate`` [s], [m].
    """
    if cycles < 2:
        raise InputDataError(f"at least two cycles are needed, got {cycles}")
    if not (amplitude > 0 and frequency > 0 and sample_rate > 0):
        raise InputDataError("amplitude, frequency and sample rate must be positive")
    duration = cycles / frequency
    count = int(round(duration * sample_rate)) + 1
    times = np.arange(count) / sample_rate
    window = raised_cosine_fade(count, sample_rate, fade_in_cycles / frequency, 0.0)
    return times, amplitude * np.sin(2.0 * np.pi * frequency * times) * window


def band_limited_noise(
    duration: float,
    sample_rate: float = 5120.0,
    low: float = 0.5,
    high: float = 50.0,
    peak_to_peak: float = 0.010,
    fade: float = 0.5,
    seed: int = 20240611,
) -> tuple[np.ndarray, np.ndarray]:
    """White Gaussian noise, band-limited, faded and scaled to an exact peak-to-peak value.

    Steps: ``numpy.random.default_rng(seed).standard_normal``; an ideal zero-phase
    band-pass in the frequency domain (the real FFT bins outside ``[low, high]`` Hz are
    set to zero; no phase is changed); raised-cosine fades over ``fade`` s at both
    ends; a scale factor so that max − min equals ``peak_to_peak`` exactly.

    The ideal filter was chosen over a 4th-order Butterworth because the latter is
    only about 15 dB down at 60 Hz (even applied forwards and backwards), and the
    command must have no content in the 70–400 Hz read-out band.

    Returns
    -------
    times, values : [s], [m]
    """
    if not (duration > 2 * fade and sample_rate > 0 and 0 <= low < high < sample_rate / 2):
        raise InputDataError(
            f"noise: need duration > 2·fade, 0 ≤ low < high < Nyquist; got duration {duration}, "
            f"fade {fade}, band {low}–{high} Hz at {sample_rate} Hz"
        )
    count = int(round(duration * sample_rate))
    generator = np.random.default_rng(seed)
    white = generator.standard_normal(count)
    spectrum = np.fft.rfft(white)
    frequencies = np.fft.rfftfreq(count, d=1.0 / sample_rate)
    spectrum[(frequencies < low) | (frequencies > high)] = 0.0
    filtered = np.fft.irfft(spectrum, n=count)
    filtered *= raised_cosine_fade(count, sample_rate, fade, fade)
    filtered *= peak_to_peak / (filtered.max() - filtered.min())
    return np.arange(count) / sample_rate, filtered


def central_difference(values: np.ndarray, sample_rate: float) -> np.ndarray:
    """Derivative on the sample grid: central differences inside, one-sided at the ends."""
    return np.gradient(np.asarray(values, dtype=float), 1.0 / sample_rate)


@dataclass
class Cycle:
    """One evaluated cycle: the samples of the last cycle and its two half-cycles."""

    time: np.ndarray
    stroke: np.ndarray
    velocity: np.ndarray
    force: np.ndarray | None
    rebound: np.ndarray  # boolean mask: velocity > 0 (extension)
    compression: np.ndarray  # boolean mask: velocity < 0

    def peak_force(self, direction: str, static: float = 0.0) -> float:
        """Largest |force − static| over the ``direction`` half-cycle [N] (a magnitude)."""
        return float(np.max(np.abs(self.force[getattr(self, direction)] - static)))


def last_cycle(
    time: np.ndarray,
    stroke: np.ndarray,
    velocity: np.ndarray,
    frequency: float,
    force: np.ndarray | None = None,
) -> Cycle:
    """The samples of the last full period ``1/frequency`` and its half-cycles by velocity sign."""
    return _cycle(time, stroke, velocity, force, time >= time[-1] - (1.0 + 1e-9) / frequency)


def full_cycles(
    time: np.ndarray,
    stroke: np.ndarray,
    velocity: np.ndarray,
    frequency: float,
    force: np.ndarray | None = None,
) -> list[Cycle]:
    """Every full period of the record counted back from its end, oldest first.

    The last is :func:`last_cycle`'s; each earlier one ends where the next begins.
    """
    period = 1.0 / frequency
    count = int(np.floor((time[-1] - time[0]) / period * (1.0 + 1e-9)))
    cycles = [last_cycle(time, stroke, velocity, frequency, force)] if count else []
    for back in range(1, count):
        end = time[-1] - back * period * (1.0 + 1e-9)
        keep = (time >= end - period) & (time < end)
        cycles.append(_cycle(time, stroke, velocity, force, keep))
    return cycles[::-1]


#: Stroke-phase sectors of a loop, each 360°/LOOP_SECTORS wide, their edges on the
#: reversals: 0° is full extension, 180° full compression; the stroke compresses from
#: 0° to 180° and extends (rebound) from 180° to 360°. A sector straddling a reversal
#: would average a force that flips sign there (friction) to nothing.
LOOP_SECTORS = 8


def stroke_phase(stroke: np.ndarray, velocity: np.ndarray, frequency: float) -> np.ndarray:
    """Phase θ [°, 0–360) of each sample of a sine stroke: x − x̄ = X·cos θ, v = −X·ω·sin θ."""
    centred = stroke - 0.5 * (np.max(stroke) + np.min(stroke))
    scaled_velocity = velocity / (2.0 * np.pi * frequency)
    return np.degrees(np.arctan2(-scaled_velocity, centred)) % 360.0


def loop_sectors(cycle: Cycle, frequency: float, static: float = 0.0) -> np.ndarray:
    """Mean force − ``static`` [N] in each stroke-phase sector of one cycle (:data:`LOOP_SECTORS`).

    Raises
    ------
    InputDataError
        If a sector holds no sample (a cycle too coarsely sampled or not a sine).
    """
    width = 360.0 / LOOP_SECTORS
    phase = stroke_phase(cycle.stroke, cycle.velocity, frequency)
    sector = np.minimum(np.floor(phase / width).astype(int), LOOP_SECTORS - 1)
    counts = np.bincount(sector, minlength=LOOP_SECTORS)
    if not counts.all():
        raise InputDataError(
            f"a force-displacement loop has no sample in the stroke-phase sector(s) "
            f"{', '.join(f'{k * width:g}–{(k + 1) * width:g}°' for k in np.nonzero(counts == 0)[0])}",
            hint=f"a loop needs a sine stroke sampled at least {4 * LOOP_SECTORS} times a cycle",
        )
    sums = np.bincount(sector, weights=cycle.force - static, minlength=LOOP_SECTORS)
    return sums / counts


def loop_shape(sector_means: np.ndarray) -> np.ndarray:
    """Sector means over their root mean square: the loop's shape, free of any force gain."""
    return sector_means / float(np.sqrt(np.mean(np.square(sector_means))))


def sector_direction(sector: int) -> str:
    """``"compression"`` or ``"rebound"``: which way the stroke goes in a sector."""
    return "compression" if sector < LOOP_SECTORS // 2 else "rebound"


def _cycle(time, stroke, velocity, force, keep) -> Cycle:
    velocity_cycle = velocity[keep]
    return Cycle(
        time=time[keep],
        stroke=stroke[keep],
        velocity=velocity_cycle,
        force=None if force is None else force[keep],
        rebound=velocity_cycle > 0,
        compression=velocity_cycle < 0,
    )


def peak_velocities(cycle: Cycle) -> dict[str, float]:
    """Largest velocity magnitude in each half-cycle: ``{"rebound": ..., "compression": ...}``."""
    rebound = float(cycle.velocity[cycle.rebound].max()) if cycle.rebound.any() else 0.0
    compression = (
        float(-cycle.velocity[cycle.compression].min()) if cycle.compression.any() else 0.0
    )
    return {"rebound": rebound, "compression": compression}


@dataclass
class CorrectedRun:
    """The outcome of :func:`correct_amplitude`: the last run and how it got there."""

    amplitude: float
    achieved: dict[str, float]
    iterations: int
    result: object
    cycle: Cycle


def correct_amplitude(
    run: Callable[[float], tuple[object, Cycle]],
    target_velocity: float,
    initial_amplitude: float,
    tolerance: float = 0.01,
    max_iterations: int = 8,
    both_directions: bool = False,
) -> CorrectedRun:
    """Scale the command amplitude until the achieved peak velocity is within ``tolerance``.

    The achieved peak velocity is the mean of the rebound and compression peaks (half
    the peak-to-peak velocity of the evaluated cycle), so a rig whose response is
    slightly asymmetric (a compliant mount, an offset) still converges; with
    ``both_directions`` each direction must be within ``tolerance`` on its own.
    ``run(amplitude)`` simulates and returns ``(result, cycle)``. After each run the
    amplitude is multiplied by target / achieved (a secant step on a response that is
    nearly proportional to the amplitude).

    Raises
    ------
    InputDataError
        If the tolerance is not reached in ``max_iterations`` runs.
    """
    amplitude = initial_amplitude
    achieved: dict[str, float] = {}
    for iteration in range(1, max_iterations + 1):
        result, cycle = run(amplitude)
        achieved = peak_velocities(cycle)
        mean = 0.5 * (achieved["rebound"] + achieved["compression"])
        checked = achieved.values() if both_directions else (mean,)
        error = max(abs(v - target_velocity) for v in checked) / target_velocity
        if error <= tolerance:
            return CorrectedRun(amplitude, achieved, iteration, result, cycle)
        if not mean > 0:
            break
        amplitude *= target_velocity / mean
    raise InputDataError(
        f"peak velocity {target_velocity:g} m/s not reached within {tolerance:.0%} after "
        f"{max_iterations} runs: achieved rebound {achieved.get('rebound', 0):.4g}, "
        f"compression {achieved.get('compression', 0):.4g} m/s (last amplitude {amplitude:.4g} m)",
        hint="the assembly may be asymmetric or saturate; check the rig or raise max_iterations",
        details={"target_velocity": target_velocity, "achieved": achieved},
    )
