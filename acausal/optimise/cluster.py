"""Evaluating a study's designs on a Dask distributed cluster (``acausal optimize --dask ADDRESS``).

Cluster workers share no files with the driver. The driver sends them, as data,
the resolved study (its design space and objective settings are already parsed)
and the assembly as the texts of its YAML files (:class:`AssemblyBundle`). Each
worker writes the files into a folder of its own once, compiles or loads the
model from its own cache, and checks that it built the driver's model (the
same model hash), so a worker with other component plugins or another
acausal version is refused rather than trusted.

Designs travel in chunks, a few per worker, not one future per design; the
driver commits a chunk's evaluations as its future completes. A worker that
dies costs its chunk in flight: the scheduler runs the chunk again on another
worker (up to the scheduler's ``allowed-failures``, 3 by default), and nothing
of it was recorded, so no design is lost or recorded twice.
"""

from __future__ import annotations

import os
import tempfile
import threading
from dataclasses import dataclass
from pathlib import Path

from acausal import load
from acausal.errors import InputDataError
from acausal.optimise.evaluator import DesignEvaluator, EvaluatorSpec, chunks

__all__ = ["AssemblyBundle", "dask_simulate", "open_client"]


@dataclass(frozen=True)
class AssemblyBundle:
    """An assembly as data: the text of each of its YAML files, by path relative to their common folder.

    Attributes
    ----------
    files:
        ``{relative path: text}``.
    root:
        The relative path of the top-level assembly file.
    """

    files: dict[str, str]
    root: str

    @classmethod
    def of(cls, assembly) -> AssemblyBundle:
        """The bundle of a loaded :class:`~acausal.model.assembly.Assembly` and its sub-assemblies."""
        documents = assembly.documents()
        common = Path(_common_folder([document.path for document in documents]))
        return cls(
            {str(d.path.relative_to(common)): d.text for d in documents},
            str(documents[0].path.relative_to(common)),
        )

    def write(self, folder: Path) -> Path:
        """Write the files under ``folder``; the top-level file's path."""
        for name, text in self.files.items():
            path = folder / name
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
        return folder / self.root


def _common_folder(paths: list[Path]) -> str:
    return os.path.commonpath([str(path.parent) for path in paths])


def open_client(address: str):
    """A :class:`distributed.Client` on the scheduler at ``address``, or a located error.

    Raises
    ------
    InputDataError
        If dask.distributed is not installed or the scheduler does not answer.
    """
    try:
        # deferred: dask.distributed is optional (the cluster extra) and slow to import.
        from distributed import Client
    except ImportError:
        raise InputDataError(
            "--dask needs dask.distributed, which is not installed",
            hint="pip install 'distributed' on the driver and on every worker",
        ) from None
    try:
        return Client(address, timeout="20s")
    except (OSError, TimeoutError, ValueError) as error:
        raise InputDataError(
            f"--dask {address}: no Dask scheduler answered ({error})",
            hint="start one with `dask scheduler` and workers with `dask worker ADDRESS`, "
            "and give the address it prints (tcp://HOST:8786)",
        ) from None


def dask_simulate(client, spec: EvaluatorSpec, bundle: AssemblyBundle):
    """``simulate(designs)`` for the study's batch evaluator, on the cluster of ``client``.

    A chunk's evaluations are yielded as its future completes, so the driver
    commits them then, not at the end of the generation.
    """
    # deferred: dask.distributed is optional (the cluster extra) and slow to import.
    from distributed import as_completed

    # Sent once, kept on the cluster; the tasks refer to it.
    [payload] = client.scatter([(spec, bundle)], broadcast=True, hash=False)

    def simulate(designs: list[tuple[int, ...]]):
        # Worker threads, counted anew each generation: the cluster may have grown or shrunk.
        threads = sum(client.nthreads().values())
        futures = [
            client.submit(_evaluate_chunk_on_cluster, payload, chunk, pure=False)
            for chunk in chunks(designs, threads)
        ]
        for future in as_completed(futures):
            yield from future.result()

    return simulate


_EVALUATORS: dict = {}
_LOCK = threading.Lock()


def _evaluate_chunk_on_cluster(payload, chunk):
    """Run on a Dask worker: build this study's evaluator once per worker process, evaluate ``chunk``."""
    spec, bundle = payload
    key = (spec.model_hash, spec.settings_hash)
    with _LOCK:
        if key not in _EVALUATORS:
            _EVALUATORS[key] = _evaluator_from_bundle(spec, bundle)
    return _EVALUATORS[key].evaluate_chunk(chunk)


def _evaluator_from_bundle(spec: EvaluatorSpec, bundle: AssemblyBundle) -> DesignEvaluator:
    folder = Path(tempfile.mkdtemp(prefix="acausal-study-"))
    model = load(bundle.write(folder)).compile()
    if model.metadata["key"] != spec.model_hash:
        raise InputDataError(
            f"a Dask worker built the model {model.metadata['key'][:12]}, not the driver's "
            f"{spec.model_hash[:12]}",
            hint="install the same acausal version and component plugins on every worker",
        )
    return DesignEvaluator(spec, model)
