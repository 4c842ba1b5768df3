"""The compile cache: generated modules keyed by a hash of everything they depend on.

The key hashes the text of every YAML file of the assembly, the source files of
every component type it uses, the source of ``acausal`` itself (the generator),
and the versions of Python, numba and sympy. A warm start computes the key from
file texts alone (no component is imported, no sympy), finds the module and its
metadata, and numba serves the machine code from its own cache beside the module.

What is loaded is verified: the metadata records a SHA-256 of the generated
source, checked before the module runs, so a module cut short, edited or with
code planted in it is never executed. A damaged entry (metadata, module, or
numba's index and data files, which fail when numba loads them at import) is
removed whole and rebuilt once, with a warning. A cache folder that cannot be
written is replaced by a temporary one for the run, with a warning.
"""

from __future__ import annotations

import atexit
import hashlib
import importlib.util
import json
import logging
import os
import platform
import shutil
import sys
import tempfile
from functools import cache, lru_cache
from importlib.metadata import version
from pathlib import Path

from platformdirs import user_cache_dir

from acausal.errors import AcausalError
from acausal.model.registry import source_files_for

GENERATOR_VERSION = "1"
#: Keys without which a metadata file is treated as damaged (and the model rebuilt);
#: the two hashes are absent from the metadata of older versions, whose entries are rebuilt.
REQUIRED_METADATA = frozenset(
    {
        "title",
        "counts",
        "index",
        "states",
        "modes",
        "values",
        "parameters",
        "outputs",
        "key",
        "source_sha256",
        "numba_sha256",
    }
)
#: How much of an underlying error a warning or an error message quotes.
REASON_LENGTH = 200

logger = logging.getLogger(__name__)


class DamagedEntry(Exception):
    """A cache entry that exists but cannot be used; the message says what is wrong."""


def cache_directory() -> Path:
    """``$ACAUSAL_CACHE_DIR``, or the per-user cache folder; a temporary one if it is not writable."""
    configured = os.environ.get("ACAUSAL_CACHE_DIR")
    if configured:
        return _writable_or_temporary(Path(configured).expanduser())
    return _writable_or_temporary(Path(user_cache_dir("acausal")))


@cache
def _writable_or_temporary(folder: Path) -> Path:
    """``folder`` if its models can be written there, else a temporary folder (warned once)."""
    try:
        (folder / "models").mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=folder / "models").close()
    except OSError as error:
        temporary = Path(tempfile.mkdtemp(prefix="acausal-cache-"))
        atexit.register(shutil.rmtree, temporary, ignore_errors=True)
        logger.warning(
            "warning: the compile cache %s cannot be written (%s); "
            "this run compiles into %s, which is removed at exit",
            folder,
            error.strerror or error,
            temporary,
        )
        return temporary
    return folder


@lru_cache(maxsize=1)
def _library_digest() -> str:
    digest = hashlib.sha256()
    root = Path(__file__).parents[1]  # the acausal package
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    for package in ("numba", "sympy", "numpy"):
        digest.update(f"{package}={version(package)}".encode())
    digest.update(f"python={platform.python_version()} generator={GENERATOR_VERSION}".encode())
    return digest.hexdigest()


def cache_key(assembly, options: dict) -> str:
    """The hash that names the generated module of ``assembly`` compiled with ``options``."""
    digest = hashlib.sha256()
    digest.update(_library_digest().encode())
    digest.update(assembly.text_hash().encode())
    for type_name in sorted(assembly.component_types()):
        digest.update(type_name.encode())
        for path in source_files_for(type_name):
            digest.update(path.read_bytes())
    digest.update(json.dumps(options, sort_keys=True).encode())
    return digest.hexdigest()[:32]


def module_paths(key: str) -> tuple[Path, Path]:
    """(generated module, metadata JSON) for a key."""
    folder = cache_directory() / "models"
    return folder / f"model_{key}.py", folder / f"model_{key}.json"


def source_digest(source: str) -> str:
    """The SHA-256 of a generated module's text, as its metadata records it."""
    return hashlib.sha256(source.encode()).hexdigest()


def load_metadata(key: str) -> dict | None:
    """The metadata of the entry of ``key``, or None if there is none (or it is not finished).

    Raises
    ------
    DamagedEntry
        If the metadata does not parse, lacks a key (an older format), or has no module.
    """
    module_path, metadata_path = module_paths(key)
    if not metadata_path.exists():
        return None  # no entry, or one still being compiled (the metadata is written last)
    try:
        metadata = json.loads(metadata_path.read_text())
    except (OSError, json.JSONDecodeError, UnicodeDecodeError) as error:
        raise DamagedEntry(f"the metadata does not parse: {error}") from error
    if not isinstance(metadata, dict):
        raise DamagedEntry("the metadata is not a JSON object")
    missing = sorted(REQUIRED_METADATA - metadata.keys())
    if missing:
        raise DamagedEntry(f"the metadata lacks {', '.join(missing)}")
    if not module_path.exists():
        raise DamagedEntry("the generated module is missing")
    return metadata


def verified_source(key: str, metadata: dict) -> str:
    """The text of the generated module of ``key``, checked against the hash in its metadata.

    Raises
    ------
    DamagedEntry
        If the module cannot be read or is not the text its metadata describes.
    """
    module_path, _ = module_paths(key)
    try:
        source = module_path.read_text()
    except (OSError, UnicodeDecodeError) as error:
        raise DamagedEntry(f"the generated module cannot be read: {error}") from error
    if source_digest(source) != metadata["source_sha256"]:
        raise DamagedEntry("the generated module is not the one compiled (cut short or edited)")
    return source


def import_generated(key: str, source: str):
    """Run ``source`` as the generated module of ``key``; numba compiles or loads its code here.

    The text given is what runs, not the file read again, so what was verified is
    what is executed; the module's ``__file__`` is its cache path, where numba keeps
    its index and data files.

    Raises
    ------
    DamagedEntry
        If running the module fails (numba raises on an index or data file it cannot
        load); errors of the model itself (``AcausalError``) pass unchanged.
    """
    module_path, _ = module_paths(key)
    name = f"acausal_generated_{key}"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, module_path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        exec(compile(source, str(module_path), "exec"), module.__dict__)
    except BaseException as error:
        del sys.modules[name]
        if isinstance(error, AcausalError) or not isinstance(error, Exception):
            raise
        raise DamagedEntry(f"loading it failed: {describe(error)}") from error
    return module


def describe(error: BaseException) -> str:
    """The type and first line of ``error``, cut to a length a one-line message can hold."""
    lines = str(error).strip().splitlines()
    text = f"{type(error).__name__}: {lines[0]}" if lines else type(error).__name__
    return text if len(text) <= REASON_LENGTH else text[: REASON_LENGTH - 1] + "…"


def numba_files(key: str) -> list[Path]:
    """Numba's index (``.nbi``) and data (``.nbc``) files of the generated module of ``key``.

    Numba names them ``<module>.<function>-<line>.py<version>.nbi`` and
    ``….<number>.nbc``, in ``__pycache__`` beside the module, under
    ``$NUMBA_CACHE_DIR`` if that is set, or in its per-user cache if
    ``__pycache__`` cannot be written (``numba.core.caching``'s locators).
    """
    # deferred: numba loads only to find its files, which a cached part's check never needs
    from numba.core import config

    # deferred: numba's cache locator, for the same reason
    from numba.core.caching import _CacheLocator

    # deferred: numba's per-user cache folder, for the same reason
    from numba.misc.appdirs import AppDirs

    module_path, _ = module_paths(key)
    subfolder = _CacheLocator.get_suitable_cache_subpath(str(module_path))
    folders = [module_path.parent / "__pycache__"]
    if config.CACHE_DIR:
        folders.append(Path(config.CACHE_DIR) / subfolder)
    folders.append(Path(AppDirs(appname="numba", appauthor=False).user_cache_dir) / subfolder)
    return [
        path
        for folder in folders
        for pattern in ("*.nbi", "*.nbc")
        for path in sorted(folder.glob(f"{module_path.stem}.{pattern}"))
    ]


def numba_digests(key: str) -> dict[str, str]:
    """The SHA-256 of each of numba's files of the module of ``key``.

    By path relative to the module's folder, so that a cache copied or moved
    whole is still verified.
    """
    folder = module_paths(key)[0].parent
    return {
        os.path.relpath(path, folder): hashlib.sha256(path.read_bytes()).hexdigest()
        for path in numba_files(key)
    }


def verify_numba_files(key: str, metadata: dict) -> None:
    """Check numba's files against the hashes recorded when numba wrote them.

    A damaged data file need not fail as it loads: measured with numba 0.68, a
    few flipped bytes in a ``.nbc`` either load silently or abort the process in
    an LLVM assertion, which no ``except`` can catch. A file that is missing, or
    that the record does not name, is not checked: numba compiles what it lacks
    and the record is brought up to date after the import.

    Raises
    ------
    DamagedEntry
        If a file differs from the one recorded.
    """
    recorded = metadata["numba_sha256"]
    for path, digest in numba_digests(key).items():
        if recorded.get(path, digest) != digest:
            raise DamagedEntry(f"numba's file {Path(path).name} is not the one numba wrote")


def remove_damaged(key: str, damage: DamagedEntry) -> None:
    """Remove the entry of ``key`` whole and say so in one line on stderr.

    The metadata goes first, so that a process reading meanwhile finds no entry
    rather than metadata without its module.
    """
    module_path, metadata_path = module_paths(key)
    for path in (metadata_path, module_path, *numba_files(key)):
        path.unlink(missing_ok=True)
    logger.warning(
        "warning: compile cache entry %s was damaged (%s); removed, building it again",
        module_path.with_suffix(""),
        damage,
    )
