"""The compiler pipeline: named, timed passes from an Assembly to a CompiledModel.

::

    cache_lookup → flatten → structural_index → alias → structure → index_reduction
      → lower (with parameter hoisting) → generate → numba

Each pass is timed (``compile_seconds`` in ``acausal check --json``). A warm
start skips all of them: the cache key is computed from file texts, and the
generated module and its metadata are loaded as they are.
"""

from __future__ import annotations

import json
import os
import time as clock
from contextlib import contextmanager
from pathlib import Path

from acausal.compile import cache
from acausal.errors import AcausalError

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


def compile_assembly(assembly, close_exposed_ports: bool | None = None):
    """Compile ``assembly`` or load it from the cache; returns a CompiledModel."""
    from acausal.simulate.model import CompiledModel

    if close_exposed_ports is None:
        close_exposed_ports = bool(assembly.ports)
    options = {"close_exposed_ports": close_exposed_ports}
    timer = PassTimer()
    with timer("cache_lookup"):
        key = cache.cache_key(assembly, options)
        metadata = cache.load_metadata(key)
    if metadata is not None:
        with timer("numba"):
            try:
                module = cache.import_generated(key)
            except Exception:  # a damaged cache entry (a file cut short, edited): rebuild it
                module = None
        if module is not None:
            metadata = _moved_to(metadata, assembly.path)
            metadata["load_seconds"] = timer.report()
            return CompiledModel(metadata, module, from_cache=True)

    from acausal.compile.build import build_model

    metadata, source = build_model(assembly, timer, options)
    metadata["key"] = key
    module_path, metadata_path = cache.module_paths(key)
    cache.write_atomically(module_path, source)
    with timer("numba"):
        try:
            module = cache.import_generated(key)
        except AcausalError:
            raise
        except Exception as error:  # a generator bug, not a model error: keep the evidence
            raise RuntimeError(
                f"generated module {module_path} failed to compile: {error}"
            ) from error
    metadata["compile_seconds"] = timer.report()
    cache.write_atomically(metadata_path, json.dumps(metadata, indent=1))
    return CompiledModel(metadata, module, from_cache=False)


def check_assembly(assembly) -> dict:
    """What ``acausal check`` reports for ``assembly``.

    A part (an assembly that exposes ports) cannot be simulated, so its check runs
    the symbolic passes only: no numba compilation, which for a part checked with
    free ends (a massless floating body, several state sets) can cost a minute.
    """
    if not assembly.ports:
        return compile_assembly(assembly).check_report()
    from acausal.simulate.model import structure_report

    options = {"close_exposed_ports": True}
    timer = PassTimer()
    with timer("cache_lookup"):
        key = cache.cache_key(assembly, options)
        metadata = cache.load_metadata(key)
    if metadata is not None:
        return structure_report(metadata, cached=True)
    from acausal.compile.build import build_model

    metadata, _ = build_model(assembly, timer, options)
    metadata["compile_seconds"] = timer.report()
    return structure_report(metadata, cached=False)
