"""``eps_PSD``: the rod-acceleration spectrum against the reference design's."""

from __future__ import annotations

from acausal.errors import InputDataError
from acausal.objectives.scoring import DEFAULT_ALPHA, matched_series, signed_percent

__all__ = ["VibrationLevel"]


class VibrationLevel:
    """``eps_PSD`` [%]: the rod-acceleration PSD against the reference design's.

    eps_PSD = 100/34 · Σ_f sgn(d)·|d|^alpha with d = (A_f − A_ref,f)/tol_dB over
    f = 70, 80, …, 400 Hz, A the PSD level [dB re 1 (m/s²)²/Hz]. The paper prints
    1/(b − a) before the sum (a = 70, b = 400 Hz); we take the mean over the 34
    points, so the value does not depend on the frequency step. Signed: negative is
    quieter than the reference, which scores 0 against itself.

    Settings
    --------
    psd_tolerance_dB:
        tol_dB; default 2 dB.
    frequency_range_Hz:
        ``(a, b)``, the frequencies scored, both included; default (70, 400) Hz.
    alpha:
        The error-metric exponent; default 1.
    """

    name = "eps_PSD"
    procedures = ("nvh",)
    defaults = {
        "psd_tolerance_dB": 2.0,
        "frequency_range_Hz": (70.0, 400.0),
        "alpha": DEFAULT_ALPHA,
    }

    def score(self, results, reference, settings) -> float:
        levels = matched_series(
            self.name, results, reference, "nvh", "frequency", ("psd_dB",), "Hz"
        )
        low, high = settings["frequency_range_Hz"]
        chosen = [(f, a, ref) for f, _, a, ref in levels if low <= f <= high]
        if not chosen:
            raise InputDataError(
                f"objective '{self.name}': the nvh table has no frequency in {low:g}-{high:g} Hz",
                hint="check the setting frequency_range_Hz",
            )
        tolerance = settings["psd_tolerance_dB"]
        return signed_percent(((a - ref) / tolerance for _, a, ref in chosen), settings["alpha"])
