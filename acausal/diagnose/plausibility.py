"""Unit slips in a measurement set, caught against its model before any fit.

A set whose forces were written in kN (or whose strokes in mm) reads as plain
numbers, often within the magnitudes :mod:`acausal.diagnose.measurements` accepts;
a fit then presses every parameter against a range end and reports a good fit of a
gain. Compared with what the model predicts at the unit's nominal parameters, such
a set is off by a factor near 1000, which no model error explains.
"""

from __future__ import annotations

import math

import numpy as np

from acausal.errors import InputDataError, Location

# Measured over predicted (median per test) beyond this factor either way is refused:
# the geometric middle of 1 and 1000, so a slip by 1000 is never nearer to agreement.
UNIT_FACTOR = 30.0
# The likely slip when the measured numbers are smaller, and when they are larger.
FORCE_HINTS = (
    "forces must be in N: was the file written in kN?",
    "forces must be in N: was the file written in mN?",
)
STROKE_HINTS = (
    "the amplitude must be in m: was it written in mm in measurement.yaml?",
    "the displacement must be in m: was the file written in mm?",
)


def check_units(observations, evaluation, where: Location) -> None:
    """Refuse a test whose forces or strokes are off by :data:`UNIT_FACTOR` or more.

    The strokes of time-series tests are compared with the test's declared amplitude,
    the peak forces with the model's prediction at the unit's nominal parameters.

    Parameters
    ----------
    observations:
        The set's :class:`~acausal.diagnose.calibrate.Observations`.
    evaluation:
        The model's :class:`~acausal.diagnose.calibrate.Evaluation` of the peak
        forces at the nominal parameters
        (:func:`~acausal.diagnose.calibrate.peak_forces_at`).
    where:
        The measurement set's location, for the message.

    Raises
    ------
    InputDataError
        Naming the test, the factor and the likely unit.
    """
    points = observations.points
    for point in points:
        if point.cycle is not None:
            stroke = 0.5 * float(np.ptp(point.cycle.stroke))
            _check_ratio(
                stroke / point.amplitude,
                f"{point.test}: the measured stroke amplitude is",
                f"the test's amplitude {point.amplitude:g} m",
                STROKE_HINTS,
                where,
            )
    if not points:
        return
    tests = dict.fromkeys(point.test for point in points)
    for test in tests:
        rows = [i for i, point in enumerate(points) if point.test == test]
        predicted = np.abs(evaluation.predicted[rows])
        measured = np.abs(evaluation.measured[rows])
        compared = predicted > 0
        if compared.any():
            ratio = float(np.median(measured[compared] / predicted[compared]))
            _check_ratio(
                ratio,
                f"{test}: the measured peak forces are",
                "the model's at the nominal parameters",
                FORCE_HINTS,
                where,
            )


def _check_ratio(ratio: float, subject: str, reference: str, hints: tuple, where) -> None:
    """Refuse ``ratio`` (measured over expected) beyond :data:`UNIT_FACTOR`, naming the unit."""
    if 1.0 / UNIT_FACTOR < ratio < UNIT_FACTOR:
        return
    if ratio < 1:
        factor, side, hint = (1.0 / ratio if ratio > 0 else math.inf), "smaller", hints[0]
    else:
        factor, side, hint = ratio, "larger", hints[1]
    raise InputDataError(f"{subject} {factor:.3g} times {side} than {reference}", where, hint=hint)
