"""The ``acausal`` command: a thin layer that parses arguments and calls the Python API.

Model and input errors exit with status 1 and a one-line message naming the
file, line, component and port (``--debug`` shows the traceback); a bad option
value (zero, negative, NaN or infinite where that means nothing) exits with
status 2 and one line naming the option, before any file is read. With
``--json`` stdout carries exactly one JSON object; progress and warnings go to stderr.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from acausal.errors import AcausalError, InputDataError, Location, shorten
from acausal.files import fallback_folder, prepare_output_folder


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line, like the model errors."""

    def error(self, message: str):
        self.exit(2, f"error: {self.prog}: {message} (see {self.prog} --help)\n")


def positive_number(text: str) -> float:
    """An argparse ``type``: a finite number above zero (a rate, a duration, a tolerance)."""
    number = _finite_number(text)
    if not number > 0:
        raise _refused(text, "must be above zero")
    return number


def non_negative_number(text: str) -> float:
    """An argparse ``type``: a finite number, zero or above (a threshold)."""
    number = _finite_number(text)
    if number < 0:
        raise _refused(text, "must be zero or above")
    return number


def fraction(text: str) -> float:
    """An argparse ``type``: a finite number strictly between 0 and 1 (a relative tolerance)."""
    number = _finite_number(text)
    if not 0 < number < 1:
        raise _refused(text, "must lie between 0 and 1, e.g. 1e-6")
    return number


def positive_integer(text: str) -> int:
    """An argparse ``type``: a whole number of at least one (a count, a budget)."""
    try:
        number = int(text)
    except ValueError:
        raise _refused(text, "is not a whole number") from None
    if number < 1:
        raise _refused(text, "must be 1 or more")
    return number


def _finite_number(text: str) -> float:
    try:
        number = float(text)
    except ValueError:
        raise _refused(text, "is not a number") from None
    if not math.isfinite(number):
        raise _refused(text, "must be a finite number")
    return number


def _refused(text: str, why: str) -> argparse.ArgumentTypeError:
    """The error of an option value, quoted short: a value may be any length."""
    return argparse.ArgumentTypeError(f"'{shorten(text)}' {why}")


def main(argv: list[str] | None = None) -> int:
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


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="acausal",
        description="Acausal component modelling: check and simulate YAML assemblies.",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    commands = parser.add_subparsers(dest="command", required=True)

    check = commands.add_parser("check", help="compile an assembly and report its structure")
    check.add_argument("assembly")
    check.add_argument("--json", action="store_true", help="one JSON object on stdout")
    check.set_defaults(handler=_check)

    simulate = commands.add_parser(
        "simulate", help="simulate an assembly and write results.csv and a plot"
    )
    simulate.add_argument("assembly")
    simulate.add_argument(
        "--stop-time", type=positive_number, help="end time [s] (not with --procedure)"
    )
    simulate.add_argument(
        "--procedure", help="run a test procedure instead: fv, nvh, stress (or a registered one)"
    )
    simulate.add_argument("--design", help="design file (decoded through its design space)")
    simulate.add_argument(
        "--velocities",
        type=positive_number,
        nargs="+",
        help="target peak velocities [m/s] (fv, stress)",
    )
    simulate.add_argument("--duration", type=positive_number, help="noise record length [s] (nvh)")
    simulate.add_argument(
        "--tolerance-band", type=positive_number, help="± fraction shaded on the fv figure"
    )
    simulate.add_argument(
        "--band", help="force-velocity band file drawn on the fv figure (e.g. paper_fv_band.yaml)"
    )
    simulate.add_argument(
        "--set", action="append", default=[], metavar="PATH=VALUE", help="set a parameter (SI)"
    )
    simulate.add_argument("--set-file", help="YAML mapping {parameter path: value in SI}")
    simulate.add_argument(
        "--input",
        action="append",
        default=[],
        metavar="NAME=FILE.csv",
        help="drive a declared input from a CSV table: time [s] and a column NAME (SI)",
    )
    simulate.add_argument(
        "--sample-rate", type=positive_number, default=1000.0, help="output samples per second"
    )
    simulate.add_argument("--rtol", type=fraction, default=1e-6, help="relative tolerance")
    simulate.add_argument("--out", default="out", help="output folder")
    simulate.add_argument("--json", action="store_true")
    simulate.set_defaults(handler=_simulate)

    components = commands.add_parser("components", help="list the registered component types")
    components.add_argument("--json", action="store_true")
    components.set_defaults(handler=_components)

    from acausal.diagnose.command import add_calibrate_parser, add_diagnose_parser

    add_calibrate_parser(commands)
    add_diagnose_parser(commands)
    from acausal.optimise.command import add_optimize_parser

    add_optimize_parser(commands)
    return parser


def _check(arguments) -> int:
    from acausal import load
    from acausal.simulate.model import check_assembly

    report = check_assembly(load(arguments.assembly))
    if arguments.json:
        print(json.dumps(report))
    else:
        print(_format_check(report))
    return 0


def _format_check(report: dict) -> str:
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


def _parameters(arguments, model) -> dict[str, float]:
    """The run's parameter overrides: ``--design``, then ``--set-file``, then ``--set``.

    Later sources override earlier ones; the design's slots are checked against
    ``model`` so that a slot it lacks is named with its design-space variable.
    """
    values: dict[str, float] = {}
    if arguments.design:
        from acausal.design import load_design

        values.update(load_design(arguments.design, model=model))
    if arguments.set_file:
        from acausal.model.paths import resolve_path
        from acausal.model.yaml_source import expect_mapping, expect_number, load_yaml

        document = load_yaml(resolve_path(arguments.set_file))
        where = Location(file=str(document.path))
        mapping = expect_mapping(document.data, "--set-file", where)
        for path, value in mapping.items():
            try:
                values[str(path)] = expect_number(value, str(path), where)
            except AcausalError:
                # Not quoted: a stray file named by --set-file may hold anything (a secret).
                raise InputDataError(
                    f"'{shorten(path)}' must be a number in SI",
                    mapping.location_of(path),
                    hint="a --set-file holds 'parameter.path: number' lines only",
                ) from None
    for item in arguments.set:
        path, separator, value = item.partition("=")
        if not separator or not path:
            raise InputDataError(
                f"--set '{shorten(item)}' must read PATH=VALUE, e.g. --set m1.m=2.0"
            )
        values[path.strip()] = _set_number(path.strip(), value)
    return values


def _set_number(path: str, text: str) -> float:
    """The VALUE of ``--set PATH=VALUE``: a finite number (not true/false, NaN or inf)."""
    from acausal.model.yaml_source import expect_number

    try:
        return expect_number(text, f"--set {path}")
    except AcausalError as error:
        raise InputDataError(error.message, hint=error.hint) from None


def _input_files(items: list[str]) -> dict[str, str]:
    """``--input NAME=FILE.csv`` items as ``{name: file}``."""
    files: dict[str, str] = {}
    for item in items:
        name, separator, file = item.partition("=")
        name, file = name.strip(), file.strip()
        if not separator or not name or not file:
            raise InputDataError(
                f"--input '{shorten(item)}' must read NAME=FILE.csv, "
                "e.g. --input road_height=road.csv"
            )
        if name in files:
            raise InputDataError(f"--input {name} is given twice")
        files[name] = file
    return files


def _input_tables(files: dict[str, str], model, stop_time: float) -> dict:
    """Read each ``--input`` table as ``{name: (times, values)}``, checked to cover [0, stop_time].

    A table has ``time`` [s] and a column named as the input, or exactly one other column.
    """
    import numpy as np

    from acausal.diagnose.measurements import read_table
    from acausal.errors import did_you_mean

    signals = {}
    for name, file in files.items():
        if name not in model.inputs:
            raise InputDataError(
                f"--input {shorten(name)}: no input '{shorten(name)}' in {model.metadata['title']}",
                hint=did_you_mean(name, model.inputs, "inputs"),
            )
        table = read_table(file, ("time",), (), other_columns=True)
        others = [column for column in table.columns if column != "time"]
        column = name if name in others else others[0] if len(others) == 1 else None
        if column is None:
            raise InputDataError(
                f"missing column '{name}'"
                + (f" (columns {shorten(', '.join(others), 100)})" if others else " (only 'time')"),
                Location(file=str(table.path), line=table.header_line),
                hint=f"name the column {name}, or give time and exactly one other column",
            )
        times, values = table["time"], table[column]
        if times.size < 2:
            raise table.error(0, "time", "an input table needs at least two rows")
        steps = np.diff(times)
        if np.any(steps <= 0):
            row = int(np.nonzero(steps <= 0)[0][0]) + 1
            raise table.error(
                row, "time", f"time {times[row]:g} s does not increase (after {times[row - 1]:g} s)"
            )
        if times[0] > 0.0 or times[-1] < stop_time:
            row = 0 if times[0] > 0.0 else times.size - 1
            raise table.error(
                row,
                "time",
                f"the table covers {times[0]:g} s to {times[-1]:g} s, "
                f"not the run from 0 s to {stop_time:g} s",
                hint="extend the table or shorten --stop-time",
            )
        signals[name] = (times, values)
    return signals


def _simulate(arguments) -> int:
    from acausal import load

    if arguments.band and arguments.procedure != "fv":
        raise InputDataError(
            "--band is drawn on the force-velocity figure: use it with --procedure fv"
        )
    tables = _input_files(arguments.input)
    if arguments.procedure:
        if tables:
            name = (
                "displacement_command" if "displacement_command" in tables else next(iter(tables))
            )
            raise InputDataError(
                f"--input {name}=... does not go with --procedure"
                + (
                    " (the procedure drives displacement_command)"
                    if name == "displacement_command"
                    else " (a procedure takes inputs only as constants)"
                ),
                hint=f"use --set {name}=VALUE to hold an input constant",
            )
        if arguments.stop_time is not None:
            raise InputDataError("--stop-time does not go with --procedure (the procedure sets it)")
        from acausal.procedures.command import run_procedure_command

        return run_procedure_command(arguments)
    if arguments.stop_time is None:
        raise InputDataError("simulate needs --stop-time T, or --procedure fv|nvh|stress")

    folder = prepare_output_folder(arguments.out)
    model = load(arguments.assembly).compile()
    result = model.simulate(
        arguments.stop_time,
        parameters=_parameters(arguments, model),
        inputs=_input_tables(tables, model, arguments.stop_time),
        sample_rate=arguments.sample_rate,
        rtol=arguments.rtol,
    )

    def write(folder: Path) -> list[Path]:
        from acausal.simulate.plot import plot_outputs

        result.to_csv(folder / "results.csv")
        plot_outputs(result, folder / "results.png", title=model.metadata["title"])
        return [folder / "results.csv", folder / "results.png"]

    csv_path, plot_path = write_or_fall_back(folder, write, "simulate")
    summary = {
        "results": str(csv_path),
        "plot": str(plot_path),
        "outputs": list(result.outputs),
        "samples": int(result.time.size),
        "statistics": result.statistics,
        "initial": result.initial,
    }
    if arguments.json:
        print(json.dumps(summary))
    else:
        print(
            f"wrote {csv_path} ({result.time.size} samples of {', '.join(result.outputs)}) and {plot_path}"
        )
    return 0


def write_or_fall_back(folder: Path, write, what: str) -> list[Path]:
    """``write(folder)``, or where it failed late (a disk filled), ``write`` to a fallback folder.

    The output folder was checked before the compute (:func:`prepare_output_folder`),
    so a failure here is rare; the computed result is still kept, and the warning
    on stderr says where.

    Parameters
    ----------
    folder:
        The checked output folder.
    write:
        ``write(folder) -> [written paths]``.
    what:
        The command, for the fallback folder's name.

    Raises
    ------
    InputDataError
        If the fallback cannot be written either.
    """
    try:
        return write(folder)
    except OSError as error:
        reason = error.strerror or type(error).__name__
    fallback = fallback_folder(what)
    try:
        written = write(fallback)
    except OSError as error:
        raise InputDataError(
            f"cannot write the results to {folder} ({reason}) nor to {fallback} "
            f"({error.strerror or type(error).__name__})",
            hint="free some disk space and run again",
        ) from None
    print(
        f"warning: cannot write to {folder} ({reason}): the results are in {fallback}",
        file=sys.stderr,
    )
    return written


def _components(arguments) -> int:
    from acausal.model.registry import describe_all

    described = describe_all()
    if arguments.json:
        print(json.dumps(described))
        return 0
    for name, info in described.items():
        ports = ", ".join(f"{p} ({d['domain']})" for p, d in info["ports"].items())
        print(f"{name}: {info['description']}")
        print(f"    ports: {ports or 'none'}")
        for parameter, data in info["parameters"].items():
            print(f"    {parameter} = {data['default']:g} {data['unit']}  {data['description']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
