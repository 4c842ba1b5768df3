"""``acausal check ASSEMBLY``: compile an assembly and report its structure.

With ``--json`` stdout holds the report of ``acausal.load(ASSEMBLY).check()``;
otherwise a few lines: the equations and unknowns, the structural index and
states, the algebraic loops, the compile seconds and the initial values fixed,
freed and changed.
"""

from __future__ import annotations

import acausal
from acausal.cli.arguments import print_report


def add_parser(commands) -> None:
    """Register the ``check`` subcommand on the ``acausal`` subparsers."""
    parser = commands.add_parser("check", help="compile an assembly and report its structure")
    parser.add_argument("assembly")
    parser.add_argument("--json", action="store_true", help="one JSON object on stdout")
    parser.set_defaults(handler=run)


def run(arguments) -> int:
    """Check ``arguments.assembly``; returns the exit status."""
    report = acausal.load(arguments.assembly).check()
    print_report(report, arguments.json, format_check)
    return 0


def format_check(report: dict) -> str:
    """The structure report as a few human-readable lines."""
    lines = [
        f"{report['assembly']}",
        f"  {report['equations']} equations, {report['unknowns']} unknowns (flattened, before alias elimination)",
        f"  structural index {report['index']}, {report['states']} states"
        + (
            f", {len(report['modes'])} state sets chosen at run time"
            if len(report["modes"]) > 1
            else ""
        ),
        f"  states: {', '.join(report['modes'][0])}",
    ]
    for loop in report["algebraic_loops"]:
        lines.append(
            f"  algebraic loop of {loop['size']} equations, {loop['tearing_variables']} tearing variable(s)"
        )
    timings = ", ".join(f"{k} {v:.3f}" for k, v in report["compile_seconds"].items())
    lines.append(
        f"  compile seconds: {timings}" + (" (loaded from the cache)" if report["cached"] else "")
    )
    initial = report.get("initial")
    if initial:
        lines.append("  initial values:")
        for item in initial["fixed"]:
            lines.append(f"    fixed    {item['variable']} = {item['value']:g}")
        for item in initial["freed"]:
            lines.append(
                f"    freed    {item['variable']} (start {item['start']:g}): {item['reason']}"
            )
        for item in initial["changed"]:
            lines.append(
                f"    changed  {item['variable']}: start {item['start']:g} -> {item['value']:g}"
            )
    for note in report.get("notes", []):
        lines.append(f"  note: {note}")
    return "\n".join(lines)
