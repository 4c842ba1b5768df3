"""Diagnosis of the sim-to-real gap: measured data and calibration against the real unit.

``load_measurement_set(folder)`` reads a measurement set (``measurement.yaml`` and
its CSV files, :mod:`acausal.diagnose.measurements`); ``calibrate(folder)`` fits
the assembly's uncertain parameters to it by bounded least squares and scores the
fit in and out of sample (:mod:`acausal.diagnose.calibrate`). The command
``acausal calibrate`` is :mod:`acausal.cli.calibrate`.
"""

from __future__ import annotations

from acausal.diagnose.calibrate import CalibrationError, calibrate
from acausal.diagnose.measurements import MeasurementSet, load_measurement_set

__all__ = ["CalibrationError", "MeasurementSet", "calibrate", "load_measurement_set"]
