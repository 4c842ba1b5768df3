"""The compile cache: generated modules keyed by a hash of everything they depend on.

The key hashes the text of every YAML file of the assembly, the source files of
every component type it uses, the source of ``acausal`` itself (the generator),
and the versions of Python, numba and sympy. A warm start computes the key from
file texts alone (no component is imported, no sympy), finds the module and its
metadata, and numba serves the machine code from its own cache beside the module.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import platform
import sys
import tempfile
from functools import lru_cache
from pathlib import Path

import acausal
from acausal.model.registry import source_files_for

GENERATOR_VERSION = "1"
#: Keys without which a metadata file is treated as damaged (and the model rebuilt).
REQUIRED_METADATA = frozenset(
    {"title", "counts", "index", "states", "modes", "values", "parameters", "outputs", "key"}
)


def cache_directory() -> Path:
    """``$ACAUSAL_CACHE_DIR``, or the per-user cache folder."""
    configured = os.environ.get("ACAUSAL_CACHE_DIR")
    if configured:
        return Path(configured).expanduser()
    from platformdirs import user_cache_dir

    return Path(user_cache_dir("acausal"))


@lru_cache(maxsize=1)
def _library_digest() -> str:
    digest = hashlib.sha256()
    root = Path(acausal.__file__).parent
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    from importlib.metadata import version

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


def load_metadata(key: str) -> dict | None:
    module_path, metadata_path = module_paths(key)
    if not (module_path.exists() and metadata_path.exists()):
        return None
    try:
        metadata = json.loads(metadata_path.read_text())
    except (OSError, json.JSONDecodeError, UnicodeDecodeError):
        return None  # a damaged entry is rebuilt
    if not isinstance(metadata, dict) or not metadata.keys() >= REQUIRED_METADATA:
        return None
    return metadata


def import_generated(key: str):
    """Import the generated module of ``key`` (numba compiles or loads from its cache here)."""
    module_path, _ = module_paths(key)
    name = f"acausal_generated_{key}"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, module_path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    return module
