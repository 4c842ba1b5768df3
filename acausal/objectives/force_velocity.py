"""``eps_DF``: force conformity, how far the force–velocity points lie outside the target band."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

from acausal.errors import InputDataError, Location
from acausal.model.paths import resolve_path
from acausal.objectives.band import ForceVelocityBand, load_force_velocity_band
from acausal.objectives.scoring import DEFAULT_ALPHA, procedure_table, signed_percent

__all__ = ["ForceConformity"]


class ForceConformity:
    """``eps_DF`` [%]: how far the force–velocity points lie outside the target band.

    eps_DF = 100/N · Σ_points (distance outside [F_min, F_max] / (F_max − F_min))^alpha,
    N the number of band points (12 in the paper's Tables 4 and 5); zero inside the
    band. Forces are magnitudes [N], matched to band points by target velocity
    [m/s] and direction. The reference design is not used.

    Settings
    --------
    band:
        The band file (resolved as every catalogue path) or a loaded
        :class:`~acausal.objectives.band.ForceVelocityBand`; default ``paper_fv_band.yaml``,
        the installed ``catalogs/paper_fv_band.yaml`` (found from any working directory).
    alpha:
        The error-metric exponent; default 1.
    """

    name = "eps_DF"
    procedures = ("fv",)
    defaults = {"band": "paper_fv_band.yaml", "alpha": DEFAULT_ALPHA}

    def prepare(self, settings: Mapping, referring: Path | None) -> dict:
        """``settings`` with the band file read, looked for first beside ``referring`` (a study file)."""
        band = settings["band"]
        if isinstance(band, ForceVelocityBand):
            return dict(settings)
        where = Location(file=str(referring) if referring else str(band))
        path = resolve_path(str(band), referring, kind="catalogue", where=where)
        return {**settings, "band": load_force_velocity_band(path)}

    def score(self, results, reference, settings) -> float:
        table = procedure_table(results, "fv", self.name, "design")
        band = settings["band"]
        if not isinstance(band, ForceVelocityBand):
            band = load_force_velocity_band(band)
        deviations = []
        for point in band.points:
            force = _force_at(table, point.velocity, point.direction, band)
            width = point.maximum - point.minimum
            if width <= 0.0:
                raise InputDataError(
                    f"band {band.path}: {point.direction} at {point.velocity:g} m/s has no width "
                    f"(min = max = {point.minimum:g} N)",
                    hint="eps_DF divides by F_max - F_min; give the point a tolerance",
                )
            outside = max(point.minimum - force, force - point.maximum, 0.0)
            deviations.append(outside / width)
        return signed_percent(deviations, settings["alpha"])


def _force_at(table: Mapping, velocity: float, direction: str, band: ForceVelocityBand) -> float:
    """The force [N] of the fv table at a band point's velocity and direction."""
    velocities = [float(v) for v in table["velocity"]]
    for index, candidate in enumerate(velocities):
        # The table echoes the requested target velocities, so equality up to rounding.
        if math.isclose(candidate, velocity, rel_tol=1e-9, abs_tol=1e-12):
            return float(table[direction][index])
    raise InputDataError(
        f"the fv table has no point at {velocity:g} m/s, a velocity of the band {band.path} "
        f"(table velocities: {', '.join(f'{v:g}' for v in velocities)})",
        hint=f"run fv with velocities={list(band.velocities)}",
    )
