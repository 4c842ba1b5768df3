"""Checking a parameter value against its declared bounds (shared by compile and run time)."""

from __future__ import annotations

import math

from acausal.errors import InputDataError, Location, shorten


def checked_value(
    path: str,
    value,
    unit: str,
    bounds,
    location: Location | None = None,
) -> float:
    """``value`` as a float, or an :class:`InputDataError` if it is not a finite number within ``bounds``."""
    # A boolean is an int to Python, but 'm: true' is a mistake, not a mass of 1 kg.
    if isinstance(value, bool):
        raise InputDataError(
            f"parameter '{path}' must be a number, got the true/false value {value}",
            location,
            hint="YAML reads yes/no/on/off/true/false as true/false values; write a number",
        )
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputDataError(
            f"parameter '{path}' must be a number, got {shorten(repr(value))}", location
        ) from None
    if not math.isfinite(number):
        raise InputDataError(f"parameter '{path}' must be finite, got {number!r}", location)
    lower, upper = bounds
    if (lower is not None and number < lower) or (upper is not None and number > upper):
        raise InputDataError(
            f"parameter '{path}' = {number:g} {unit} is outside its bounds "
            f"[{'-inf' if lower is None else lower}, {'inf' if upper is None else upper}]",
            location,
            hint="choose a value inside the bounds the component declares",
        )
    return number
