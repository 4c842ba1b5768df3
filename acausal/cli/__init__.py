"""The ``acausal`` command: a thin layer that parses arguments and calls the Python API.

Model and input errors exit with status 1 and a one-line message naming the
file, line, component and port (``--debug`` shows the traceback); a bad option
value (zero, negative, NaN or infinite where that means nothing) exits with
status 2 and one line naming the option, before any file is read. With
``--json`` stdout carries exactly one JSON object; progress and warnings go to stderr.

Each subcommand is a module here with ``add_parser(commands)`` and the handler
``run(arguments)``; the helpers they share are in :mod:`acausal.cli.arguments`.
"""

from __future__ import annotations

import json
import sys

from acausal.cli import calibrate, check, components, diagnose, optimize, simulate
from acausal.cli.arguments import Parser
from acausal.errors import AcausalError

__all__ = ["main"]

#: The subcommands, in the order ``acausal --help`` lists them.
SUBCOMMANDS = (check, simulate, components, calibrate, diagnose, optimize)


def main(argv: list[str] | None = None) -> int:
    """Run the ``acausal`` command on ``argv`` (default: ``sys.argv[1:]``); returns the exit status."""
    parser = _parser()
    try:
        arguments = parser.parse_args(argv)
    except SystemExit as usage:  # a usage error (status 2) or --help (0), already printed
        return usage.code
    try:
        return arguments.handler(arguments)
    except AcausalError as error:
        if arguments.debug:
            raise
        if getattr(arguments, "json", False):
            print(json.dumps(error.to_json()))
        else:
            print(f"error: {error}", file=sys.stderr)
        return 1


def _parser() -> Parser:
    parser = Parser(
        prog="acausal",
        description="Acausal component modelling: check and simulate YAML assemblies.",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    commands = parser.add_subparsers(dest="command", required=True)
    for subcommand in SUBCOMMANDS:
        subcommand.add_parser(commands)
    return parser
