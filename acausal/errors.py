"""Errors raised for bad models and inputs.

Every error a user can cause derives from :class:`AcausalError`. Each carries a
machine-readable ``kind`` and, where known, the source location: the file, the
YAML line, the component instance path and the port. ``str(error)`` renders
them in one line that starts with ``file:line``, as compilers do, so editors can
jump to it.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass

#: The most characters of a value from an input (a key, a cell, a text) that a
#: message quotes, so that no input makes a message long or echoes a stray file.
SHOWN_CHARACTERS = 40
#: The same for a dotted key path or parameter path, which are longer by nature.
SHOWN_PATH_CHARACTERS = 100


@dataclass(frozen=True)
class Location:
    """Where something was declared: a file, a YAML line, a component, a port."""

    file: str | None = None
    line: int | None = None
    component: str | None = None
    port: str | None = None

    def prefix(self) -> str:
        """``file:line:`` (or what of it is known) for the start of a message."""
        if self.file is None:
            return ""
        # A file name may hold a line break: escaped, the message stays one line.
        file = printable(self.file)
        return f"{file}:{self.line}: " if self.line is not None else f"{file}: "

    def with_component(self, component: str | None, port: str | None = None) -> Location:
        return Location(self.file, self.line, component, port)


class AcausalError(Exception):
    """Base class of every model or input error.

    Parameters
    ----------
    message:
        What is wrong, in the user's terms.
    location:
        Where it was declared, if known.
    hint:
        What to do about it.
    details:
        Extra machine-readable facts (for ``--json`` output), e.g. ``surplus``.
    """

    kind = "error"

    def __init__(
        self,
        message: str,
        location: Location | None = None,
        hint: str | None = None,
        details: dict | None = None,
    ):
        self.message = message
        self.location = location or Location()
        self.hint = hint
        self.details = dict(details or {})
        super().__init__(str(self))

    def __str__(self) -> str:
        where = self.location
        subject = ""
        if where.component:
            subject = f"component '{where.component}'"
            if where.port:
                subject += f", port '{where.port}'"
            subject += ": "
        text = f"{where.prefix()}{subject}{self.message}"
        if self.hint:
            text += f" ({self.hint})"
        return text

    def to_json(self) -> dict:
        """The error as the ``--json`` object of the command line."""
        data = {"error": str(self), "kind": self.kind}
        if self.location.file:
            data["file"] = self.location.file
        if self.location.line is not None:
            data["line"] = self.location.line
        if self.location.component:
            data["component"] = self.location.component
        if self.location.port:
            data["port"] = self.location.port
        data.update(self.details)
        return data


class YamlSyntaxError(AcausalError):
    kind = "yaml"


class SchemaError(AcausalError):
    """A YAML document that parses but does not have the expected shape."""

    kind = "schema"


class MissingFileError(AcausalError):
    kind = "missing_file"


class UnknownComponentError(AcausalError):
    kind = "unknown_component"


class UnknownParameterError(AcausalError):
    kind = "unknown_parameter"


class UnknownNameError(AcausalError):
    """A dotted path (output, --set, connection) that names nothing in the assembly."""

    kind = "unknown_name"


class UnconnectedPortError(AcausalError):
    kind = "unconnected_port"


class DomainMismatchError(AcausalError):
    kind = "domain_mismatch"


class ForbiddenNameError(AcausalError):
    """A text equation that uses a name outside the whitelist."""

    kind = "forbidden_name"


class EquationSyntaxError(AcausalError):
    kind = "equation_syntax"


class UnbalancedSystemError(AcausalError):
    """More equations than unknowns, or fewer; ``details['surplus']`` lists the culprits."""

    kind = "unbalanced"


class SingularSystemError(AcausalError):
    """As many equations as unknowns, but no way to match them (structurally singular)."""

    kind = "singular"


class InitialisationError(AcausalError):
    kind = "initialisation"


class IntegratorError(AcausalError):
    """The integrator failed; ``details`` names the time, the step size and the worst state."""

    kind = "integrator"


class InputDataError(AcausalError):
    """Bad values given at run time: parameter overrides, input signals, data files."""

    kind = "input"


def printable(text: str) -> str:
    """``text`` with control characters (line breaks, tabs) escaped, so it prints on one line."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def shorten(value: object, limit: int = SHOWN_CHARACTERS) -> str:
    """``value`` as text for a message: on one line and at most ``limit`` characters.

    Parameters
    ----------
    value:
        What to quote; it is converted with ``str``.
    limit:
        The most characters returned; a longer text is cut and ends in ``...``.

    Returns
    -------
    str
        The text, with control characters (line breaks, tabs) escaped so the
        message stays one line.
    """
    text = printable(str(value)[: 4 * limit])  # only the start is shown: never escape megabytes
    return text if len(text) <= limit else text[: limit - 3] + "..."


def did_you_mean(name: str, choices, what: str) -> str:
    """A hint for an unknown name: the closest known ones, or the list of known ones."""
    choices = sorted(choices)
    close = difflib.get_close_matches(name, choices, n=3)
    if close:
        return (
            "did you mean "
            + " or ".join(f"'{shorten(c, SHOWN_PATH_CHARACTERS)}'" for c in close)
            + "?"
        )
    if not choices:
        return f"there are no {what}"
    shown = ", ".join(shorten(c, SHOWN_PATH_CHARACTERS) for c in choices[:20])
    shown += ", ..." if len(choices) > 20 else ""
    return f"known {what}: {shown}"
