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
from pathlib import Path

from acausal.errors import (
    SHOWN_PATH_CHARACTERS,
    Location,
    MissingFileError,
    shorten,
)
from acausal.files import NOT_A_FILE, file_kind

__all__ = ["INSTALLED_PACKAGES", "installed_folders", "resolve_path"]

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
        if file_kind(candidate) == "file":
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


def _tried(candidate: Path) -> str:
    """A place tried, for the message, with what stood there if it was not a file."""
    shown = shorten(candidate, SHOWN_PATH_CHARACTERS)
    kind = file_kind(candidate)
    return f"{shown} ({NOT_A_FILE[kind]})" if kind in NOT_A_FILE else shown
