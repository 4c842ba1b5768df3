"""The compiler pipeline: named, timed passes from an Assembly to a generated module.

::

    cache_lookup → flatten → structural_index → alias → structure → index_reduction
      → lower (with parameter hoisting) → generate → numba

Each pass is timed (``compile_seconds`` in ``acausal check --json``). A warm
start skips all of them: the cache key is computed from file texts, and the
generated module and its metadata are loaded as they are. The simulator wraps
them in a :class:`~acausal.simulate.model.CompiledModel`.
"""

from __future__ import annotations

import json
import os
import time as clock
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

from acausal.compile import cache
from acausal.compile.report import structure_report
from acausal.errors import AcausalError, Location
from acausal.files import write_atomically

#: The passes a cold compile runs and times, in order (``compile_seconds`` has each, and ``total``).
PASSES = (
    "cache_lookup",
    "flatten",
    "structural_index",
    "alias",
    "structure",
    "index_reduction",
    "lower",
    "generate",
    "numba",
)


@dataclass(frozen=True)
class GeneratedModule:
    """What the compiler produces: the module of numba functions and its metadata (JSON)."""

    metadata: dict
    module: ModuleType
    from_cache: bool


class PassTimer:
    """Seconds per named pass."""

    def __init__(self):
        self.seconds: dict[str, float] = {}

    @contextmanager
    def __call__(self, name: str):
        start = clock.perf_counter()
        try:
            yield
        finally:
            self.seconds[name] = self.seconds.get(name, 0.0) + clock.perf_counter() - start

    def report(self) -> dict[str, float]:
        out = {name: round(value, 6) for name, value in self.seconds.items()}
        out["total"] = round(sum(self.seconds.values()), 6)
        return out


def _moved_to(metadata: dict, path) -> dict:
    """The cached metadata with its file locations moved to where this assembly now lives.

    The key hashes file contents, not places, so an identical assembly in another
    folder reuses the entry; its messages must name the folder in use, not the first one.
    """
    first, now = Path(metadata["title"]).parent, Path(path).parent
    if first == now:
        return metadata
    old, new = (json.dumps(os.path.join(str(folder), ""))[1:-1] for folder in (first, now))
    return json.loads(json.dumps(metadata).replace(old, new))


def compile_assembly(assembly, close_exposed_ports: bool | None = None) -> GeneratedModule:
    """Compile ``assembly`` or load it from the cache.

    A damaged cache entry is removed and built again, once: if the build fails
    to load as well, an error names the cache folder to delete.
    """
    if close_exposed_ports is None:
        close_exposed_ports = bool(assembly.ports)
    options = {"close_exposed_ports": close_exposed_ports}
    timer = PassTimer()
    with timer("cache_lookup"):
        key = cache.cache_key(assembly, options)
    try:
        model = _cached_model(key, assembly.path, timer)
    except cache.DamagedEntry as damage:
        cache.remove_damaged(key, damage)
        return _build_and_store(assembly, key, options, timer, attempts=1)
    if model is not None:
        return model
    # Numba files left by an unfinished or damaged earlier build may fail the first load.
    return _build_and_store(assembly, key, options, timer, attempts=2)


def _cached_model(key: str, path, timer: PassTimer) -> GeneratedModule | None:
    """The module of the cache entry of ``key``, or None if there is none.

    Raises
    ------
    cache.DamagedEntry
        If the entry's metadata, module or numba files are damaged.
    """
    with timer("cache_lookup"):
        metadata = cache.load_metadata(key)
        if metadata is None:
            return None
        source = cache.verified_source(key, metadata)
        cache.verify_numba_files(key, metadata)
    with timer("numba"):
        module = cache.import_generated(key, source)
    _record_numba_files(key, metadata)
    metadata = _moved_to(metadata, path)
    metadata["load_seconds"] = timer.report()
    return GeneratedModule(metadata, module, from_cache=True)


def _record_numba_files(key: str, metadata: dict) -> None:
    """Record numba's files again if the import changed them (numba compiled what it lacked)."""
    digests = cache.numba_digests(key)
    if digests != metadata["numba_sha256"]:
        metadata["numba_sha256"] = digests
        _, metadata_path = cache.module_paths(key)
        write_atomically(metadata_path, json.dumps(metadata, indent=1))


def _build_and_store(
    assembly, key: str, options: dict, timer: PassTimer, attempts: int
) -> GeneratedModule:
    """Compile ``assembly`` into the cache entry of ``key``: the module, then its metadata."""
    from acausal.compile.build import build_model  # deferred: a warm start never imports sympy

    metadata, source = build_model(assembly, timer, options)
    metadata["key"] = key
    metadata["source_sha256"] = cache.source_digest(source)
    with timer("numba"):
        module = _store_and_import(assembly, key, source, attempts)
    metadata["numba_sha256"] = cache.numba_digests(key)
    metadata["compile_seconds"] = timer.report()
    _, metadata_path = cache.module_paths(key)
    write_atomically(metadata_path, json.dumps(metadata, indent=1))
    return GeneratedModule(metadata, module, from_cache=False)


def _store_and_import(assembly, key: str, source: str, attempts: int):
    """Write the generated module and import it, removing the entry and retrying on failure."""
    module_path, _ = cache.module_paths(key)
    for attempt in range(1, attempts + 1):
        write_atomically(module_path, source)
        try:
            return cache.import_generated(key, source)
        except cache.DamagedEntry as damage:
            if attempt == attempts:
                raise AcausalError(
                    f"the compiled model {module_path} does not load ({damage})",
                    Location(file=str(assembly.path)),
                    hint=(
                        f"delete the cache folder {module_path.parent} and run again; "
                        "if it fails again, this is a bug in acausal: report it"
                    ),
                ) from damage
            cache.remove_damaged(key, damage)


def check_part(assembly) -> dict:
    """What ``acausal check`` reports for ``assembly``, a part (it exposes ports).

    A part cannot be simulated, so its check runs the symbolic passes only: no
    numba compilation, which for a part checked with free ends (a massless
    floating body, several state sets) can cost a minute.
    """
    options = {"close_exposed_ports": True}
    timer = PassTimer()
    with timer("cache_lookup"):
        key = cache.cache_key(assembly, options)
        try:
            metadata = cache.load_metadata(key)
        except cache.DamagedEntry:
            metadata = None  # built below without storing; the next compile repairs the entry
    if metadata is not None:
        return structure_report(metadata, cached=True)
    from acausal.compile.build import build_model  # deferred: a cached part never imports sympy

    metadata, _ = build_model(assembly, timer, options)
    metadata["compile_seconds"] = timer.report()
    return structure_report(metadata, cached=False)
