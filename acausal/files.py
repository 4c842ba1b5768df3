"""Files: output folders checked before any compute, atomic writes, and CSV tables.

A command that computes for minutes and then finds its ``--out`` folder read-only
or its disk full would lose the result. :func:`prepare_output_folder` creates the
folder and test-writes a file there first; :func:`fallback_folder` gives a place
to put a result whose own folder failed late (a disk that filled during the run).
:func:`write_atomically` writes a file so that no reader sees it half written.

:func:`read_table` reads the CSV tables of measurements and of ``--input``:
optional ``#`` comment lines, then a header, then rows of finite numbers, with
every error located at its line and naming the row and the column. Reading is
bounded (:func:`read_text`): no table above
:data:`MAX_TABLE_BYTES` is read.
"""

from __future__ import annotations

import math
import os
import stat
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from acausal.errors import (
    AcausalError,
    InputDataError,
    Location,
    MissingFileError,
    did_you_mean,
    shorten,
)

if TYPE_CHECKING:
    import numpy as np

__all__ = [
    "MAX_TABLE_BYTES",
    "NOT_A_FILE",
    "Table",
    "fallback_folder",
    "file_kind",
    "prepare_output_folder",
    "read_table",
    "read_text",
    "write_atomically",
]

#: The largest CSV table read, in bytes: some 60 s at 10 kHz of six channels, read
#: in a few seconds; beyond it a record should be decimated or cut first.
MAX_TABLE_BYTES = 64 * 2**20


def prepare_output_folder(path: str | os.PathLike, option: str = "--out") -> Path:
    """Create ``path`` if needed and prove a file can be written there.

    Parameters
    ----------
    path:
        The output folder.
    option:
        The command-line option that named it, for the message.

    Returns
    -------
    Path
        The folder.

    Raises
    ------
    InputDataError
        If the folder cannot be created or written (read-only, not a folder,
        no room), naming the folder and the option.
    """
    folder = Path(path).expanduser()
    where = Location(file=str(folder))
    try:
        folder.mkdir(parents=True, exist_ok=True)
        handle, probe = tempfile.mkstemp(dir=folder, prefix=".acausal-write-test-")
        try:
            os.write(handle, b"acausal")
            os.fsync(handle)
        finally:
            os.close(handle)
            os.unlink(probe)
    except OSError as error:
        reason = error.strerror or type(error).__name__
        raise InputDataError(
            f"cannot write the output folder named by {option}: {reason}",
            location=where,
            hint=f"give {option} a folder you can write, on a disk with room",
        ) from None
    return folder


def fallback_folder(what: str) -> Path:
    """A fresh folder in the system's temporary folder, for a result whose own folder failed."""
    return Path(tempfile.mkdtemp(prefix=f"acausal-{what}-"))


def write_atomically(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` so that a reader never sees a partial file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(handle, "w") as stream:
            stream.write(text)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


@dataclass
class Table:
    """Columns of a CSV file: numbers as float arrays, the ``text`` columns as strings."""

    path: Path
    columns: dict[str, np.ndarray]
    lines: np.ndarray  # the file line of each row, for errors found later
    header_line: int | None = None

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def error(self, row: int, column: str, message: str, hint: str | None = None):
        """An :class:`InputDataError` at data row ``row`` (0-based) and ``column``."""
        return InputDataError(
            f"row {row + 1}, column '{shorten(column)}': {message}",
            Location(file=str(self.path), line=int(self.lines[row])),
            hint=hint,
        )


def read_table(
    path: str | Path,
    required: tuple[str, ...],
    optional: tuple[str, ...],
    text=(),
    other_columns: bool = False,
) -> Table:
    """Read a CSV file: ``#`` comments, a header naming ``required`` and ``optional`` columns.

    Columns in ``text`` stay strings; the others must be finite numbers. With
    ``other_columns`` the header may also name columns of any other name (each once).
    """
    # deferred: import acausal reads YAML through this module and must not load numpy
    import numpy as np

    path = Path(path)
    rows = _table_rows(path)
    header_line, header_text = rows[0]
    header = [name.strip() for name in header_text.split(",")]
    at_header = Location(file=str(path), line=header_line)
    expected = (*required, *optional)
    if not set(header) & set(expected):
        # Likely not a table of this kind at all (any file can be named): its
        # first line may be anything, so it is not quoted.
        raise InputDataError(
            "the header names none of the expected columns",
            at_header,
            hint=f"expected a CSV table with the columns {', '.join(expected)}",
        )
    for name in header:
        known = other_columns or name in expected
        if not known or header.count(name) > 1:
            raise InputDataError(
                f"column '{shorten(name)}' is {'repeated' if known else 'unknown'}",
                at_header,
                hint=did_you_mean(name, expected, "columns") + "; units are SI (s, m, N, m/s², Pa)",
            )
    missing = [name for name in required if name not in header]
    if missing:
        raise InputDataError(
            f"missing column{'s' if len(missing) > 1 else ''} {', '.join(map(repr, missing))}",
            at_header,
            hint=f"the header must name {', '.join(required)}"
            + (f" and may name {', '.join(optional)}" if optional else ""),
        )
    if len(rows) < 2:
        raise InputDataError("the file holds a header but no data rows", at_header)
    cells: dict[str, list] = {name: [] for name in header}
    for row, (line, text_row) in enumerate(rows[1:], start=1):
        fields = [item.strip() for item in text_row.split(",")]
        if len(fields) != len(header):
            raise InputDataError(
                f"row {row} has {len(fields)} fields, the header {len(header)}",
                Location(file=str(path), line=line),
            )
        for name, value in zip(header, fields, strict=True):
            cells[name].append(
                value if name in text else _cell_number(value, path, line, row, name)
            )
    table = Table(path, {}, np.array([line for line, _ in rows[1:]]), header_line)
    table.columns = {
        name: np.array(values, dtype=object if name in text else float)
        for name, values in cells.items()
    }
    return table


def _table_rows(path: Path) -> list[tuple[int, str]]:
    """The file's lines that are neither blank nor ``#`` comments, with their numbers.

    Raises
    ------
    acausal.errors.AcausalError
        If the file cannot be read, is not a regular file, is larger than
        :data:`MAX_TABLE_BYTES`, is not UTF-8 or holds no header line.
    """
    content = read_text(
        path, MAX_TABLE_BYTES, hint="decimate the record or cut it to the part that is needed"
    )
    rows = [
        (number, line.strip())
        for number, line in enumerate(content.splitlines(), start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if not rows:
        raise InputDataError("the file holds no header line", Location(file=str(path)))
    return rows


def _cell_number(value: str, path: Path, line: int, row: int, column: str) -> float:
    try:
        number = float(value)
    except ValueError:
        number = None
    if number is None or not math.isfinite(number):
        raise InputDataError(
            f"row {row}, column '{column}': '{shorten(value)}' is not a finite number",
            Location(file=str(path), line=line),
            hint="write plain numbers; gaps, NaN and infinities are not accepted",
        )
    return number


def file_kind(path: Path) -> str | None:
    """``"file"``, ``"folder"``, ``"other"`` (a device, a pipe, a socket) or ``None`` if absent."""
    try:
        mode = path.stat().st_mode
    except (OSError, ValueError):  # absent, unreadable, a name too long, a NUL byte
        return None
    return _kind_of_mode(mode)


def _kind_of_mode(mode: int) -> str:
    if stat.S_ISREG(mode):
        return "file"
    return "folder" if stat.S_ISDIR(mode) else "other"


NOT_A_FILE = {
    "folder": "a folder, not a file",
    "other": "a device, a pipe or a socket, not a regular file",
}


def read_text(
    path: str | os.PathLike,
    limit: int,
    hint: str,
    decode_error: type[AcausalError] = InputDataError,
) -> str:
    """The UTF-8 text of the regular file ``path``, refused unread if larger than ``limit``.

    The file is opened without blocking (a named pipe with no writer would wait
    for one), its kind and size are checked on the open file, and at most
    ``limit + 1`` bytes are read, so a file that grows meanwhile is refused too.

    Parameters
    ----------
    path:
        The file.
    limit:
        The largest size accepted, in bytes.
    hint:
        What to do with a file that is too large, for the message.
    decode_error:
        The error raised for a file that is not UTF-8 (a YAML file's is a
        syntax error).

    Returns
    -------
    str
        The file's text, line endings untouched.

    Raises
    ------
    MissingFileError
        If the file does not exist, cannot be read, or is a folder, a device,
        a pipe or a socket.
    InputDataError
        If it is larger than ``limit``.
    decode_error
        If it is not UTF-8, naming the line of the first bad byte.
    """
    where = Location(file=str(path))
    try:
        descriptor = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except (OSError, ValueError) as error:
        raise MissingFileError(_unreadable(error), location=where) from None
    status = os.fstat(descriptor)
    kind = _kind_of_mode(status.st_mode)
    if kind != "file":
        os.close(descriptor)
        raise MissingFileError(
            f"cannot read the file: it is {NOT_A_FILE[kind]}",
            location=where,
            hint="name a regular file",
        )
    with os.fdopen(descriptor, "rb") as handle:
        content = b"" if status.st_size > limit else handle.read(limit + 1)
    if status.st_size > limit or len(content) > limit:
        raise InputDataError(
            f"the file is larger than the limit of {limit / 2**20:g} MiB",
            location=where,
            hint=hint,
        )
    try:
        return content.decode("utf-8")
    except UnicodeDecodeError as error:
        line = content[: error.start].count(b"\n") + 1
        raise decode_error(
            f"the file is not UTF-8 text (byte 0x{content[error.start]:02x} at line {line})",
            location=Location(file=str(path), line=line),
            hint="save the file as UTF-8 text",
        ) from None


def _unreadable(error: Exception) -> str:
    """Why a file could not be opened, in plain words."""
    if isinstance(error, FileNotFoundError):
        return "cannot read the file: no such file"
    if isinstance(error, PermissionError):
        return "cannot read the file: permission denied"
    if isinstance(error, OSError):
        return f"cannot read the file: {(error.strerror or type(error).__name__).lower()}"
    return "cannot read the file: the name holds a NUL character"
