"""The units a design space may declare its values in, and their conversion to SI.

Catalogues are written in the units of drawings and data sheets (shim thickness
in mm, bleed area in mm²); parameters are SI. The table is deliberately small:
a unit that is not in it is refused with the list of those that are, rather than
guessed.
"""

from __future__ import annotations

from acausal.errors import Location, UnknownNameError, did_you_mean
from acausal.model.names import shown

__all__ = ["SI_FACTORS", "to_si"]

# Factor from the declared unit to SI. Both spellings of an area are accepted
# because data sheets use both.
SI_FACTORS = {
    "-": 1.0,  # dimensionless: counts, multipliers
    "kg": 1.0,
    "N": 1.0,
    "m": 1.0,
    "mm": 1.0e-3,
    "m^2": 1.0,
    "m2": 1.0,
    "mm^2": 1.0e-6,
    "mm2": 1.0e-6,
    "Pa": 1.0,
    "MPa": 1.0e6,
    "GPa": 1.0e9,
}


def to_si(value: float, unit: str, what: str, location: Location | None = None) -> float:
    """Convert ``value`` from ``unit`` to SI.

    Parameters
    ----------
    value:
        The number as written.
    unit:
        A key of :data:`SI_FACTORS`.
    what:
        What the value belongs to (e.g. "design variable 'x1'"), for the message.
    location:
        Where the unit was written.

    Returns
    -------
    float
        The value in SI units.

    Raises
    ------
    UnknownNameError
        If ``unit`` is not in the table; the hint lists the known units.
    """
    try:
        return value * SI_FACTORS[unit]
    except (KeyError, TypeError):
        raise UnknownNameError(
            f"{what}: unknown unit {shown(unit)}",
            location=location,
            hint=did_you_mean(str(unit), SI_FACTORS, "units"),
        ) from None
