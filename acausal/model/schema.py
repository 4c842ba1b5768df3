"""Checking the shape of parsed model files: mappings, lists, numbers, text and keys.

The loaders built on :func:`acausal.model.yaml_source.load_yaml` (assemblies,
catalogues, design spaces, bands, measurement sets, studies) check each value
with the small ``expect_*`` helpers and each mapping with :func:`check_keys`.
They raise :class:`~acausal.errors.SchemaError` naming the file, the line and
the key path. Messages quote values only through :func:`acausal.errors.shorten`,
and a file whose top level is not of the expected kind is named without quoting
it.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Iterable, Mapping
from typing import Any

from acausal.errors import SHOWN_PATH_CHARACTERS, Location, SchemaError, shorten

__all__ = [
    "check_keys",
    "describe_value",
    "expect_mapping",
    "expect_number",
    "expect_sequence",
    "expect_string",
]


def describe_value(value: Any, *, quote: bool = True) -> str:
    """A value's kind in plain words, for error messages ("a list", "the text 'abc'").

    Parameters
    ----------
    value:
        The parsed value.
    quote:
        Show a number or a text (shortened by :func:`acausal.errors.shorten`);
        without it only the kind is named, for values from a file that may not
        be a model file at all.
    """
    if value is None:
        return "empty"
    if isinstance(value, bool):
        return f"the true/false value {str(value).lower()}" if quote else "a true/false value"
    if isinstance(value, (int, float)):
        return f"the number {shorten(value)}" if quote else "a number"
    if isinstance(value, str):
        return f"the text '{shorten(value)}'" if quote else "text"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, (list, tuple)):
        return "a list"
    return f"a {type(value).__name__}"


def _shown(what: str) -> str:
    """A key path as a message shows it: built from input keys, so of any length."""
    return shorten(what, SHOWN_PATH_CHARACTERS)


def _where(value: Any, location: Location | None) -> Location | None:
    """The passed location, else the value's own, so errors point somewhere."""
    return location if location is not None else getattr(value, "location", None)


def _wrong_kind(
    value: Any, what: str, where: Location | None, kind: str, *, hint: str
) -> SchemaError:
    """The error of a value that is not of ``kind``; ``what`` is the key path as shown."""
    return SchemaError(
        f"'{what}' must be {kind}, but it is {describe_value(value)}", location=where, hint=hint
    )


def expect_mapping(value: Any, what: str, location: Location | None = None) -> dict:
    """Check that ``value`` is a mapping and return it.

    Parameters
    ----------
    value:
        The parsed value.
    what:
        Its key path, e.g. ``"components.damper.parameters"``, for the message.
    location:
        Where the value was written (usually ``parent.location_of(key)``).

    Raises
    ------
    SchemaError
        If ``value`` is not a mapping.
    """
    if isinstance(value, Mapping):
        return value
    what = _shown(what)
    raise _wrong_kind(
        value,
        what,
        _where(value, location),
        "a mapping of keys to values",
        hint=f"write it as 'key: value' lines indented under '{what.rsplit('.', 1)[-1]}:'",
    )


def expect_sequence(value: Any, what: str, location: Location | None = None) -> list:
    """Check that ``value`` is a list and return it.

    Parameters
    ----------
    value, what, location:
        As for :func:`expect_mapping`.

    Raises
    ------
    SchemaError
        If ``value`` is not a list.
    """
    if isinstance(value, list):
        return value
    raise _wrong_kind(
        value,
        _shown(what),
        _where(value, location),
        "a list",
        hint="write one '- item' per line, or [item, item]",
    )


# A decimal number written as text: "1e-6", "-2.5E+3", ".5". Deliberately stricter
# than float(), which would also take "nan", "infinity" and "1_0".
_NUMBER_TEXT = re.compile(r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?")


def expect_number(
    value: Any, what: str, location: Location | None = None, *, finite: bool = True
) -> float:
    """Check that ``value`` is a number and return it as a float.

    YAML 1.1, which PyYAML implements, reads ``1e-6`` and ``1.0e6`` as *text*:
    its float syntax needs a dot and a signed exponent (``1.0e-6``). Engineers
    write ``1e-6`` all the time, so text that is a plain decimal number is
    accepted and converted here. Booleans are refused even though Python
    counts them as integers (``yes``, ``on`` and ``true`` all read as true).

    Parameters
    ----------
    value:
        The parsed value: an int, a float or numeric text.
    what, location:
        As for :func:`expect_mapping`.
    finite:
        Refuse infinities and NaN (YAML's ``.inf``, ``.nan``), which are
        almost always a mistake in a parameter.

    Raises
    ------
    SchemaError
        If ``value`` is not a number, or not finite when ``finite`` is set.
    """
    where, what = _where(value, location), _shown(what)
    if isinstance(value, bool):
        raise _wrong_kind(
            value,
            what,
            where,
            "a number",
            hint="YAML reads yes/no/on/off/true/false as true/false values; write a number",
        )
    if isinstance(value, (int, float)):
        number = float(value)
    elif isinstance(value, str) and _NUMBER_TEXT.fullmatch(value.strip()):
        number = float(value.strip())
    else:
        raise _wrong_kind(
            value, what, where, "a number", hint="write a plain number such as 0.5, 12 or 1e-6"
        )
    if finite and not math.isfinite(number):
        raise SchemaError(f"'{what}' must be a finite number, but it is {number!r}", location=where)
    return number


def expect_string(
    value: Any, what: str, location: Location | None = None, *, allow_empty: bool = False
) -> str:
    """Check that ``value`` is text and return it.

    Parameters
    ----------
    value, what, location:
        As for :func:`expect_mapping`.
    allow_empty:
        Accept the empty string.

    Raises
    ------
    SchemaError
        If ``value`` is not a string (numbers and booleans are refused, not
        converted), or is empty and ``allow_empty`` is not set.
    """
    where, what = _where(value, location), _shown(what)
    if not isinstance(value, str):
        raise _wrong_kind(
            value, what, where, "text", hint="put it in quotes if YAML reads it as something else"
        )
    if not allow_empty and not value.strip():
        raise SchemaError(f"'{what}' must not be empty", location=where)
    return value


def check_keys(
    mapping: Mapping, allowed: Iterable[str], what: str, *, required: Iterable[str] = ()
) -> None:
    """Refuse keys outside ``allowed`` and report missing ``required`` keys.

    Parameters
    ----------
    mapping:
        The mapping to check (a :class:`LocatedMapping` gives line numbers).
    allowed:
        Every key the mapping may hold. ``required`` keys are allowed implicitly.
    what:
        The mapping's key path, e.g. ``"components.damper"``, for the message.
    required:
        Keys that must be present.

    Raises
    ------
    SchemaError
        For the first unknown key, in the order written, with a did-you-mean
        suggestion and the list of allowed keys; else for the first missing
        required key.
    """
    required = list(required)
    allowed = list(dict.fromkeys([*allowed, *required]))
    allowed_text = ", ".join(allowed) if allowed else "none"
    what = _shown(what)
    if getattr(mapping, "is_document", False) and mapping and not set(mapping) & set(allowed):
        # None of the keys fits: likely not a model file at all (any file can be
        # named), so it is refused by kind and none of its text is quoted.
        raise SchemaError(
            f"the file is not {_article(what)} {what} file (its keys are none of the expected)",
            location=mapping.location,
            hint=f"expected keys: {allowed_text}",
        )
    location_of = getattr(mapping, "location_of", None)
    for key in mapping:
        if isinstance(key, str) and key in allowed:
            continue
        where = location_of(key) if location_of else None
        shown = shorten(key if isinstance(key, str) else repr(key))
        if not isinstance(key, str):
            reason = (
                "YAML reads on/off/yes/no/true/false as true/false values: put the key in quotes"
                if isinstance(key, bool)
                else "put the key in quotes"
            )
            raise SchemaError(
                f"unknown key {shown} in '{what}' (keys must be text)",
                location=where,
                hint=f"{reason}; allowed keys: {allowed_text}",
            )
        matches = difflib.get_close_matches(key, allowed, n=1)
        suggestion = f"did you mean '{matches[0]}'? " if matches else ""
        raise SchemaError(
            f"unknown key '{shown}' in '{what}'",
            location=where,
            hint=f"{suggestion}allowed keys: {allowed_text}",
            details={"key": shown, "suggestion": matches[0] if matches else None},
        )
    for key in required:
        if key not in mapping:
            raise SchemaError(
                f"missing key '{key}' in '{what}'",
                location=getattr(mapping, "location", None),
                details={"key": key},
            )


def _article(noun: str) -> str:
    return "an" if noun[:1].lower() in "aeiou" else "a"
