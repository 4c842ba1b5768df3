"""The argument helpers of the ``acausal`` command: option types, parameters, inputs, outputs.

A bad option value (zero, negative, NaN or infinite where that means nothing)
exits with status 2 and one line naming the option, before any file is read: the
argparse ``type`` functions here refuse it. The parameters of a run come from
``--design``, ``--set-file`` and ``--set`` (:func:`parameter_overrides`), its
driven inputs from ``--input NAME=FILE.csv`` (:func:`input_files`,
:func:`input_tables`), and its files go to ``--out`` or, should that fail late,
to a fallback folder (:func:`write_or_fall_back`); the report goes to stdout
(:func:`print_report`).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

from acausal.design import load_design
from acausal.errors import AcausalError, InputDataError, Location, did_you_mean, shorten
from acausal.files import fallback_folder, read_table
from acausal.model.paths import resolve_path
from acausal.model.schema import expect_mapping, expect_number
from acausal.model.yaml_source import load_yaml

__all__ = [
    "Parser",
    "fraction",
    "input_files",
    "input_tables",
    "non_negative_number",
    "parameter_overrides",
    "positive_integer",
    "positive_number",
    "setting_value",
    "write_or_fall_back",
]


class Parser(argparse.ArgumentParser):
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
    number = _converted(text, int, "is not a whole number")
    if number < 1:
        raise _refused(text, "must be 1 or more")
    return number


def _finite_number(text: str) -> float:
    number = _converted(text, float, "is not a number")
    if not math.isfinite(number):
        raise _refused(text, "must be a finite number")
    return number


def _converted(text: str, convert: Callable[[str], float], why: str) -> float:
    """``convert(text)``, or the option's error saying ``why`` where the text is no number."""
    try:
        return convert(text)
    except ValueError:
        raise _refused(text, why) from None


def _refused(text: str, why: str) -> argparse.ArgumentTypeError:
    """The error of an option value, quoted short: a value may be any length."""
    return argparse.ArgumentTypeError(f"'{shorten(text)}' {why}")


def parameter_overrides(
    design: str | None = None,
    set_file: str | None = None,
    settings: Iterable[str] = (),
    model=None,
) -> dict[str, float]:
    """The run's parameter overrides: ``--design``, then ``--set-file``, then ``--set``.

    Later sources override earlier ones.

    Parameters
    ----------
    design:
        The ``--design`` file, decoded through its design space.
    set_file:
        The ``--set-file`` YAML mapping ``{parameter path: value in SI}``.
    settings:
        The ``--set PATH=VALUE`` items.
    model:
        The compiled model, if any: the design's slots are checked against it, so
        that a slot it lacks is named with its design-space variable.

    Returns
    -------
    dict
        ``{parameter path: value in SI}``.

    Raises
    ------
    AcausalError
        For a design or ``--set-file`` that cannot be read, or a value that is not
        a finite number.
    """
    values: dict[str, float] = {}
    if design:
        values.update(load_design(design, model=model))
    if set_file:
        values.update(_set_file_values(set_file))
    for item in settings:
        path, separator, value = item.partition("=")
        if not separator or not path:
            raise InputDataError(
                f"--set '{shorten(item)}' must read PATH=VALUE, e.g. --set m1.m=2.0"
            )
        values[path.strip()] = setting_value(path.strip(), value)
    return values


def _set_file_values(set_file: str) -> dict[str, float]:
    """The ``{parameter path: value}`` of a ``--set-file``, every value a number."""
    document = load_yaml(resolve_path(set_file))
    where = Location(file=str(document.path))
    mapping = expect_mapping(document.data, "--set-file", where)
    values = {}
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
    return values


def setting_value(path: str, text: str) -> float:
    """The VALUE of ``--set PATH=VALUE``: a finite number (not true/false, NaN or inf)."""
    try:
        return expect_number(text, f"--set {path}")
    except AcausalError as error:
        raise InputDataError(error.message, hint=error.hint) from None


def input_files(items: Iterable[str]) -> dict[str, str]:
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


def input_tables(files: dict[str, str], model, stop_time: float) -> dict:
    """Read each ``--input`` table as ``{name: (times, values)}``, checked to cover [0, stop_time].

    A table has ``time`` [s] and a column named as the input, or exactly one other column.
    """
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


def write_or_fall_back(folder: Path, write: Callable[[Path], list[Path]], what: str) -> list[Path]:
    """``write(folder)``, or where it failed late (a disk filled), ``write`` to a fallback folder.

    The output folder was checked before the compute
    (:func:`acausal.files.prepare_output_folder`), so a failure here is rare; the
    computed result is still kept, and the warning on stderr says where.

    Parameters
    ----------
    folder:
        The checked output folder.
    write:
        ``write(folder) -> [written paths]``.
    what:
        The command, for the fallback folder's name.

    Returns
    -------
    list of Path
        The paths written.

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


def print_report(report: dict, as_json: bool, formatted: Callable[[dict], str]) -> None:
    """Print ``report`` on stdout: one JSON object with ``--json``, else ``formatted(report)``."""
    print(json.dumps(report) if as_json else formatted(report))
