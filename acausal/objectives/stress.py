"""``eps_S``: the peak shim bending stresses against the reference design's."""

from __future__ import annotations

from acausal.objectives.scoring import DEFAULT_ALPHA, matched_series, signed_percent
from acausal.procedures.force_velocity import DIRECTIONS

__all__ = ["ShimStress"]


class ShimStress:
    """``eps_S`` [%]: the peak shim bending stresses against the reference design's.

    eps_S = 100/6 · Σ sgn(d)·|d|^alpha with d = (σ − σ_ref)/tol_MPa over the stress
    table's velocities (1.5, 2.0, 2.5 m/s) in rebound and compression, σ the peak
    stress [MPa] of that direction's stack. Signed: negative is less stressed than
    the reference, which scores 0 against itself.

    Settings
    --------
    stress_tolerance_MPa:
        tol_MPa; default 10 MPa.
    alpha:
        The error-metric exponent; default 1.
    """

    name = "eps_S"
    procedures = ("stress",)
    defaults = {"stress_tolerance_MPa": 10.0, "alpha": DEFAULT_ALPHA}

    def score(self, results, reference, settings) -> float:
        columns = tuple(f"{direction}_MPa" for direction in DIRECTIONS)
        stresses = matched_series(
            self.name, results, reference, "stress", "velocity", columns, "m/s"
        )
        tolerance = settings["stress_tolerance_MPa"]
        return signed_percent(
            ((value - ref) / tolerance for *_, value, ref in stresses), settings["alpha"]
        )
