"""Finding the files that models refer to.

One rule, used for assemblies named on the command line, sub-assemblies, catalogues
and data files alike: a relative path written inside a file resolves against that
file's folder; failing that, against the current working directory; failing that,
against the folders installed with the package (``assemblies/`` and
``catalogs/``). An absolute path is used as is.

Reading goes through :func:`read_text`, which refuses anything but a regular
file and any file above a size limit before reading it, so that a path such as
``/dev/zero`` or a named pipe fails at once instead of hanging or filling memory.
"""

from __future__ import annotations

import importlib.util
import os
import stat
from pathlib import Path

from acausal.errors import (
    SHOWN_PATH_CHARACTERS,
    AcausalError,
    InputDataError,
    Location,
    MissingFileError,
    shorten,
)

__all__ = ["INSTALLED_PACKAGES", "installed_folders", "read_text", "resolve_path"]

# The importable top-level packages whose folders ship example assemblies and
# catalogues, by the kind of file they hold.
INSTALLED_PACKAGES = {"assembly": "assemblies", "catalogue": "catalogs"}

_KIND_ALIASES = {"assembly": "assembly", "catalogue": "catalogue", "catalog": "catalogue"}


def _package_folders(package: str) -> list[Path]:
    """The folders of a top-level package, found without importing it."""
    try:
        spec = importlib.util.find_spec(package)
    except (ImportError, ValueError):
        spec = None
    if spec is not None and spec.submodule_search_locations:
        return [Path(folder) for folder in spec.submodule_search_locations]
    # Not importable (e.g. running from a checkout whose root is not on sys.path):
    # the packages sit next to the acausal package, in a checkout and when installed.
    sibling = Path(__file__).resolve().parents[2] / package
    return [sibling] if sibling.is_dir() else []


def installed_folders(kind: str | None = None) -> list[Path]:
    """The folders installed with the package, in search order.

    Parameters
    ----------
    kind:
        ``"assembly"`` puts ``assemblies/`` first, ``"catalogue"`` (or
        ``"catalog"``) puts ``catalogs/`` first; ``None`` is as for an assembly.

    Returns
    -------
    list of pathlib.Path
        The existing folders, without duplicates.
    """
    kind = _normalise_kind(kind)
    packages = list(INSTALLED_PACKAGES.values())
    if kind == "catalogue":
        packages.reverse()
    folders: list[Path] = []
    for package in packages:
        for folder in _package_folders(package):
            if folder not in folders:
                folders.append(folder)
    return folders


def _normalise_kind(kind: str | None) -> str | None:
    if kind is None:
        return None
    try:
        return _KIND_ALIASES[kind]
    except KeyError:
        raise ValueError(f"kind must be 'assembly', 'catalogue' or None, not {kind!r}") from None


def resolve_path(
    name: str | os.PathLike,
    referring_file: str | os.PathLike | None = None,
    kind: str | None = None,
    *,
    where: Location | None = None,
) -> Path:
    """Find the file a model refers to by ``name``.

    Parameters
    ----------
    name:
        The path as written: absolute, or relative. ``~`` is expanded.
    referring_file:
        The file in which ``name`` was written, if any; its folder is searched
        first.
    kind:
        ``"assembly"`` or ``"catalogue"``: only orders the installed folders
        (``assemblies/`` first for an assembly, ``catalogs/`` first for a
        catalogue).
    where:
        The location of the reference (file and line), for the error message.
        Defaults to ``referring_file``.

    Returns
    -------
    pathlib.Path
        The absolute, resolved path of an existing file.

    Raises
    ------
    MissingFileError
        If no candidate exists; the message lists every place tried, in order,
        and ``details['tried']`` holds them as strings.
    """
    written = Path(name).expanduser()
    if written.is_absolute():
        candidates = [written]
    else:
        folders: list[Path] = []
        if referring_file is not None:
            folders.append(Path(referring_file).expanduser().resolve().parent)
        folders.append(Path.cwd())
        folders.extend(installed_folders(kind))
        candidates = []
        for folder in folders:
            candidate = folder / written
            if candidate not in candidates:
                candidates.append(candidate)

    for candidate in candidates:
        if _kind_of_file(candidate) == "file":
            return candidate.resolve()

    if where is None:
        where = Location(file=str(referring_file)) if referring_file is not None else Location()
    tried = [_tried(candidate) for candidate in candidates]
    what = f"{_normalise_kind(kind)} file" if kind else "file"
    raise MissingFileError(
        f"cannot find the {what} '{shorten(name, SHOWN_PATH_CHARACTERS)}'",
        location=where,
        hint="looked in, in order: " + "; ".join(tried),
        details={"tried": tried, "name": shorten(name, SHOWN_PATH_CHARACTERS)},
    )


def _kind_of_file(path: Path) -> str | None:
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


_NOT_A_FILE = {
    "folder": "a folder, not a file",
    "other": "a device, a pipe or a socket, not a regular file",
}


def _tried(candidate: Path) -> str:
    """A place tried, for the message, with what stood there if it was not a file."""
    shown = shorten(candidate, SHOWN_PATH_CHARACTERS)
    kind = _kind_of_file(candidate)
    return f"{shown} ({_NOT_A_FILE[kind]})" if kind in _NOT_A_FILE else shown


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
            f"cannot read the file: it is {_NOT_A_FILE[kind]}",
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
