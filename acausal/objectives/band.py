"""Force–velocity target bands: the minimum, nominal and maximum force per test point.

A band file reads::

    description: the paper's Tables 4 and 5
    points:
      - {velocity: 0.13, direction: rebound, min: 180.0, nominal: 200.0, max: 220.0}

with the target peak velocity in m/s and the forces in N as magnitudes, gas
force subtracted, as the force–velocity procedure reports them.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from acausal.errors import Location, SchemaError
from acausal.model.paths import resolve_path
from acausal.model.schema import (
    check_keys,
    expect_mapping,
    expect_number,
    expect_sequence,
    expect_string,
)
from acausal.model.yaml_source import load_yaml
from acausal.procedures.force_velocity import DIRECTIONS

__all__ = ["BandPoint", "ForceVelocityBand", "load_force_velocity_band"]

POINT_KEYS = ("velocity", "direction", "min", "nominal", "max")


@dataclass(frozen=True)
class BandPoint:
    """One test point of a band: target peak velocity [m/s], direction, forces [N]."""

    velocity: float
    direction: str
    minimum: float
    nominal: float
    maximum: float


@dataclass(frozen=True)
class ForceVelocityBand:
    """A parsed band file.

    Attributes
    ----------
    path:
        The file, resolved.
    description:
        What the band is, in words.
    points:
        Every test point, in the order written.
    """

    path: Path
    description: str
    points: tuple[BandPoint, ...]

    @property
    def velocities(self) -> tuple[float, ...]:
        """The target peak velocities [m/s] of any direction, ascending, each once."""
        return tuple(sorted({point.velocity for point in self.points}))

    def direction(self, name: str) -> tuple[BandPoint, ...]:
        """The points of direction ``name`` (``rebound`` or ``compression``), by velocity."""
        return tuple(
            sorted((p for p in self.points if p.direction == name), key=lambda p: p.velocity)
        )


def load_force_velocity_band(path: str | os.PathLike) -> ForceVelocityBand:
    """Read a band file; a relative path resolves as the package documents.

    Raises
    ------
    AcausalError
        For a missing file, malformed YAML, a wrong shape, an unknown direction,
        limits out of order (min ≤ nominal ≤ max) or a point given twice; the
        message names the file and line.
    """
    where = Location(file=str(path))
    document = load_yaml(resolve_path(path, None, kind="catalogue", where=where))
    data = document.data
    check_keys(data, ("description", "points", "notes"), "band", required=("points",))
    raw = expect_sequence(data["points"], "points", data.location_of("points"))
    points, seen = [], set()
    for index, item in enumerate(raw):
        point = _point(item, f"points[{index + 1}]", raw.location_of(index))
        if (point.velocity, point.direction) in seen:
            raise SchemaError(
                f"points[{index + 1}]: {point.direction} at {point.velocity:g} m/s is given twice",
                raw.location_of(index),
            )
        seen.add((point.velocity, point.direction))
        points.append(point)
    if not points:
        raise SchemaError("'points' is empty", data.location_of("points"))
    description = str(data.get("description", "")).strip()
    return ForceVelocityBand(document.path, description, tuple(points))


def _point(item, what: str, location: Location) -> BandPoint:
    item = expect_mapping(item, what, location)
    check_keys(item, POINT_KEYS, what, required=POINT_KEYS)
    direction = expect_string(item["direction"], f"{what}.direction", location)
    if direction not in DIRECTIONS:
        raise SchemaError(
            f"{what}: direction '{direction}' is not one of {', '.join(DIRECTIONS)}", location
        )
    velocity, minimum, nominal, maximum = (
        expect_number(item[key], f"{what}.{key}", location)
        for key in ("velocity", "min", "nominal", "max")
    )
    if velocity <= 0.0:
        raise SchemaError(f"{what}: the velocity must be positive, not {velocity:g}", location)
    if not minimum <= nominal <= maximum:
        raise SchemaError(
            f"{what}: min {minimum:g}, nominal {nominal:g}, max {maximum:g} are out of order",
            location,
            hint="forces are magnitudes in N with min <= nominal <= max",
        )
    return BandPoint(velocity, direction, minimum, nominal, maximum)
