"""Names: what a component, variable, port, input, output or design variable may be called.

Every name read from an input file follows one rule: ASCII letters, digits and
``_``, not starting with a digit, at most :data:`MAXIMUM_LENGTH` characters (a
Python identifier, ``rebound_valve``). Where a path is meant, names join with
``.`` (``damper.rebound_valve.shim_thickness``). The rule keeps a name harmless
wherever it travels: messages, CSV headers, file names and, above all,
generated source, which must never hold text from an input.

Catalogue entries are part numbers (``0.25mm-51CrV4``, ``TM-soft``), which
start with a digit and hold dots and dashes: they follow a rule of their own,
still ASCII without spaces, quotes or ``#``.

A name that breaks its rule is refused with a located
:class:`~acausal.errors.SchemaError` that shows the name repr-escaped and cut
short (:func:`shown`), so a hostile name can neither span lines nor make the
message long.
"""

from __future__ import annotations

import re
import reprlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from acausal.errors import Location, SchemaError
from acausal.model.schema import describe_value

__all__ = ["NAME", "PART_NUMBER", "PATH", "check_name", "check_names", "is_name", "shown"]

#: Characters of one name; a longer one is a mistake or an attack.
MAXIMUM_LENGTH = 64
#: Characters of a refused value shown in a message.
SHOWN_LENGTH = 40

_NAME = rf"[A-Za-z_][A-Za-z0-9_]{{0,{MAXIMUM_LENGTH - 1}}}"


@dataclass(frozen=True)
class Rule:
    """What a kind of name may look like, and how to say so."""

    pattern: re.Pattern
    description: str
    hint: str


NAME = Rule(
    re.compile(_NAME),
    "a name",
    f"use letters, digits and '_', starting with a letter or '_', at most {MAXIMUM_LENGTH} characters",
)
PATH = Rule(
    re.compile(rf"{_NAME}(?:\.{_NAME})*"),
    "a dotted path of names",
    "write names of letters, digits and '_' joined by '.', e.g. damper.flange.s",
)
PART_NUMBER = Rule(
    re.compile(rf"[A-Za-z0-9_][A-Za-z0-9_.+-]{{0,{MAXIMUM_LENGTH - 1}}}"),
    "a part number",
    "use letters, digits and '_', '.', '+', '-', e.g. 0.25mm-51CrV4",
)


# Bounded at every level, so that even a deeply nested value prints short.
_SHORT = reprlib.Repr()
_SHORT.maxstring = _SHORT.maxother = SHOWN_LENGTH
_SHORT.maxlevel = 2


def shown(value: Any) -> str:
    """``value`` for a message: repr-escaped (a newline shows as ``\\n``) and cut short."""
    return _SHORT.repr(value)


def is_name(value: Any, rule: Rule = NAME) -> bool:
    """Whether ``value`` is text that follows ``rule``."""
    return isinstance(value, str) and rule.pattern.fullmatch(value) is not None


def check_name(value: Any, what: str, location: Location | None, rule: Rule = NAME) -> str:
    """Return ``value`` if it follows ``rule``, else refuse it.

    Parameters
    ----------
    value:
        The name as parsed.
    what:
        Its key path, e.g. ``"components"`` or ``"variables of 'pendulum'"``.
    location:
        Where it was written (usually ``mapping.location_of(key)``).
    rule:
        :data:`NAME`, :data:`PATH` or :data:`PART_NUMBER`.

    Raises
    ------
    SchemaError
        If ``value`` is not text or breaks the rule; the message shows it cut short.
    """
    if is_name(value, rule):
        return value
    if not isinstance(value, str):
        raise SchemaError(
            f"{what}: the name is {describe_value(value)}, not text",
            location,
            hint="write a plain name, or put it in quotes",
        )
    raise SchemaError(f"{what}: {shown(value)} is not {rule.description}", location, rule.hint)


def check_names(
    mapping: Mapping, what: str, location: Location | None, rule: Rule = NAME
) -> Mapping:
    """Check every key of ``mapping`` with :func:`check_name`, each at its own line; return it.

    ``location`` stands in for a key whose line is unknown, and its component
    (if any) is kept on each key's location.
    """
    location_of = getattr(mapping, "location_of", None)
    for key in mapping:
        where = (location_of(key) if location_of else None) or location
        if where is not None and location is not None and location.component:
            where = where.with_component(location.component)
        check_name(key, what, where, rule)
    return mapping
