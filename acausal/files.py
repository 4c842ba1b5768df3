"""Output folders: checked before any compute, so a failure at the end loses nothing.

A command that computes for minutes and then finds its ``--out`` folder read-only
or its disk full would lose the result. :func:`prepare_output_folder` creates the
folder and test-writes a file there first; :func:`fallback_folder` gives a place
to put a result whose own folder failed late (a disk that filled during the run).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from acausal.errors import InputDataError, Location

__all__ = ["fallback_folder", "prepare_output_folder"]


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
