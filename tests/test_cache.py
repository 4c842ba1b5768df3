"""The compile cache: what is compiled once, what is served from disk, and what forces a rebuild.

A compiled model is a generated module plus a metadata JSON under
``$ACAUSAL_CACHE_DIR/models``, named by a key that hashes the YAML texts, the
component sources and the library. These tests prove that a parameter change
never recompiles, that a fresh process is served from the cache without sympy,
the compile passes or numba compiling anything, that editing the YAML makes a
new key, and that a damaged cache entry is rebuilt instead of being fatal: a
module cut short, edited or with code planted in it never runs, numba's damaged
index and data files go with the entry, and a cache folder that cannot be
written is replaced by a temporary one.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from numba.core.registry import CPUDispatcher

import acausal
from acausal.compile import cache
from acausal.errors import AcausalError

REPOSITORY = Path(__file__).resolve().parent.parent
EXAMPLES = REPOSITORY / "assemblies" / "examples"
PENDULUM = EXAMPLES / "pendulum.yaml"
TWO_MASSES = EXAMPLES / "two_masses.yaml"

DECAY = """\
description: exponential decay, the smallest model, for the cache tests
components:
  cell:
    type: equations
    parameters: {rate: 2.0}
    variables: {x: 1.0}
    equations:
      - der(x) = -rate*x
outputs: {x: cell.x}
"""

# The modules of the symbolic compiler: none of them may be imported on a warm start.
COMPILE_PASSES = (
    "acausal.compile.build",
    "acausal.compile.flatten",
    "acausal.compile.alias",
    "acausal.compile.structure",
    "acausal.compile.pantelides",
    "acausal.compile.state_selection",
    "acausal.compile.index_reduction",
    "acausal.compile.blt",
    "acausal.compile.lower",
    "acausal.compile.codegen",
    "acausal.compile.differentiate",
    "acausal.compile.system",
    "acausal.model.component",
    "acausal.model.text_equations",
)

WARM_START = """
import json, sys, time
started = time.perf_counter()
import acausal
model = acausal.load(sys.argv[1]).compile()
compiled = time.perf_counter()
result = model.simulate(1.0, sample_rate=10.0)
from numba.core.registry import CPUDispatcher
dispatchers = {
    name: value for name, value in vars(model.module).items() if isinstance(value, CPUDispatcher)
}
print(json.dumps({
    "from_cache": model.from_cache,
    "key": model.metadata["key"],
    "load_seconds": model.metadata.get("load_seconds", {}),
    "compile_call_seconds": compiled - started,
    "sympy": "sympy" in sys.modules,
    "compile_modules": sorted(name for name in COMPILE_PASSES if name in sys.modules),
    "misses": {name: sum(d.stats.cache_misses.values()) for name, d in dispatchers.items()},
    "hits": {name: sum(d.stats.cache_hits.values()) for name, d in dispatchers.items()},
    "x": result["x"].tolist(),
}))
""".replace("COMPILE_PASSES", repr(COMPILE_PASSES))


def dispatchers(module) -> dict[str, CPUDispatcher]:
    """The numba functions of a generated module, by name."""
    return {name: value for name, value in vars(module).items() if isinstance(value, CPUDispatcher)}


def numba_state(module) -> dict[str, tuple[int, int]]:
    """(compiled signatures, cache misses) of every numba function of ``module``."""
    return {
        name: (len(d.signatures), sum(d.stats.cache_misses.values()))
        for name, d in dispatchers(module).items()
    }


def write_decay(folder: Path, extra: str = "") -> Path:
    path = folder / "decay.yaml"
    path.write_text(DECAY + extra)
    return path


def test_parameter_change_does_not_compile_again():
    """A second simulation with other parameters reuses the compiled module and compiles nothing.

    The module object stays the same, no numba function gains a signature or a
    cache miss, the second run takes well under a second, and its result
    reflects the change (the two masses move exactly twice as far for twice
    the force amplitude). Compiling the same file again in the process is a
    cache hit that returns the very same module.
    """
    model = acausal.load(TWO_MASSES).compile()
    module = model.module
    base = model.simulate(1.0, sample_rate=100.0)
    before = numba_state(module)
    assert before  # the generated module does hold numba functions

    started = time.perf_counter()
    pushed = model.simulate(1.0, parameters={"push.amplitude": 8.0}, sample_rate=100.0)
    seconds = time.perf_counter() - started

    assert model.module is module
    assert numba_state(module) == before
    assert seconds < 1.0, f"a parameter change took {seconds:.2f} s: was something compiled?"
    assert np.max(np.abs(base["position"])) > 0.01
    # rtol 1e-6 with absolute tolerance rtol * nominal (1 m): 1e-5 m bounds the global error.
    np.testing.assert_allclose(pushed["position"], 2.0 * base["position"], rtol=0, atol=1e-5)

    again = acausal.load(TWO_MASSES).compile()
    assert again.from_cache
    assert again.module is module
    assert again.metadata["key"] == model.metadata["key"]


def test_fresh_process_is_served_from_the_cache():
    """A new process compiling the same file loads it from the cache: no sympy, no passes, no numba.

    The subprocess shares ``ACAUSAL_CACHE_DIR`` (and ``NUMBA_CACHE_DIR`` if set).
    After ``compile()`` and a simulation there: ``from_cache`` is true with the
    same key, sympy and the compiler-pass modules were never imported, the
    load timings name only the cache lookup and the numba load, every numba
    function of the generated module has zero cache misses (the declared entry
    points were cache hits), and the result equals this process's.
    """
    # Hash the library now, as the subprocess will (the digest is computed once per process).
    cache._library_digest.cache_clear()
    model = acausal.load(PENDULUM).compile()
    expected = model.simulate(1.0, sample_rate=10.0)["x"]
    environment = dict(os.environ)
    assert environment["ACAUSAL_CACHE_DIR"] == str(cache.cache_directory())
    completed = subprocess.run(
        [sys.executable, "-c", WARM_START, str(PENDULUM)],
        env=environment,
        cwd=REPOSITORY,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert completed.returncode == 0, completed.stderr
    report = json.loads(completed.stdout.strip().splitlines()[-1])

    assert report["key"] == model.metadata["key"], "another key: was acausal/ edited meanwhile?"
    assert report["from_cache"] is True
    assert report["sympy"] is False
    assert report["compile_modules"] == []
    assert set(report["load_seconds"]) <= {"cache_lookup", "numba", "total"}
    assert report["misses"], "the generated module holds no numba functions"
    assert all(misses == 0 for misses in report["misses"].values()), report["misses"]
    for entry in ("rhs", "jac", "observe", "select_mode"):
        assert report["hits"][entry] >= 1, report["hits"]
    np.testing.assert_allclose(report["x"], expected, rtol=0, atol=1e-12)


def test_editing_the_yaml_changes_the_key(tmp_path):
    """Any edit of the YAML text, even a comment, makes a new key and a new compile.

    The edited file is compiled afresh (``from_cache`` false, with pass timings);
    putting the original text back is served again by the first entry.
    """
    path = write_decay(tmp_path)
    first = acausal.load(path).compile()
    options = {"close_exposed_ports": False}

    write_decay(tmp_path, "# a comment is part of the text, so of the key\n")
    edited_assembly = acausal.load(path)
    new_key = cache.cache_key(edited_assembly, options)
    assert new_key != first.metadata["key"]
    assert cache.load_metadata(new_key) is None

    edited = edited_assembly.compile()
    assert edited.from_cache is False
    assert edited.metadata["key"] == new_key
    assert {"flatten", "index_reduction", "numba"} <= set(edited.metadata["compile_seconds"])
    assert edited.module is not first.module

    write_decay(tmp_path)
    back = acausal.load(path).compile()
    assert back.from_cache is True
    assert back.metadata["key"] == first.metadata["key"]


def _rebuilt_after(tmp_path, damage) -> None:
    """Compile the decay model, damage its metadata JSON with ``damage``, check it is rebuilt."""
    path = write_decay(tmp_path)
    model = acausal.load(path).compile()
    key = model.metadata["key"]
    _, metadata_path = cache.module_paths(key)
    metadata_path.write_text(damage(metadata_path.read_text()))
    try:
        rebuilt = acausal.load(path).compile()
        assert rebuilt.from_cache is False
        assert rebuilt.metadata["key"] == key
        assert json.loads(metadata_path.read_text())["key"] == key
        result = rebuilt.simulate(0.5, sample_rate=10.0)
        np.testing.assert_allclose(result["x"], np.exp(-2.0 * result.time), rtol=1e-4)
        assert acausal.load(path).compile().from_cache is True
    finally:
        # Leave no damaged entry for other tests of the same model (its rebuild in this
        # process is cheap: the module is already imported).
        metadata_path.unlink(missing_ok=True)


@pytest.mark.parametrize(
    "damage",
    [
        pytest.param(lambda text: text[: len(text) // 2], id="truncated"),
        pytest.param(lambda text: "", id="empty"),
        pytest.param(lambda text: "\x00\x00 not JSON {", id="garbage"),
        pytest.param(lambda text: "null", id="null"),
    ],
)
def test_damaged_metadata_is_rebuilt(tmp_path, damage):
    """A metadata JSON that does not parse is rebuilt on the next compile, not fatal."""
    _rebuilt_after(tmp_path, damage)


@pytest.mark.parametrize("text", ["{}", "[]"])
def test_metadata_of_the_wrong_shape_is_rebuilt(tmp_path, text):
    """Metadata that parses as JSON but is not a metadata object is rebuilt too, not fatal."""
    _rebuilt_after(tmp_path, lambda _: text)


def test_damaged_generated_module_is_rebuilt(tmp_path):
    """A generated module damaged on disk is rebuilt when a new process loads it, not fatal.

    A new process is imitated by forgetting the imported module.
    """
    # Its own text, so its own key: the damaged module must not reach other tests.
    path = write_decay(tmp_path, "# damaged-module test\n")
    model = acausal.load(path).compile()
    key = model.metadata["key"]
    module_path, _ = cache.module_paths(key)
    module_path.write_text("this is not python (\n")
    sys.modules.pop(f"acausal_generated_{key}", None)
    rebuilt = acausal.load(path).compile()
    assert rebuilt.from_cache is False
    result = rebuilt.simulate(0.5, sample_rate=10.0)
    np.testing.assert_allclose(result["x"], np.exp(-2.0 * result.time), rtol=1e-4)


# A fresh process compiles the model named in argv and simulates it: what a user's next run does.
HEALING_RUN = """
import json, sys
import acausal
model = acausal.load(sys.argv[1]).compile()
result = model.simulate(0.5, sample_rate=10.0)
print(json.dumps({
    "from_cache": model.from_cache,
    "key": model.metadata["key"],
    "time": result.time.tolist(),
    "x": result["x"].tolist(),
}))
"""

WARNING = "warning: compile cache entry"


def run_fresh(path: Path, cache_folder: Path) -> tuple[dict, list[str]]:
    """Compile and simulate ``path`` in a new process: its report and its cache warnings."""
    completed = subprocess.run(
        [sys.executable, "-c", HEALING_RUN, str(path)],
        env=dict(os.environ, ACAUSAL_CACHE_DIR=str(cache_folder)),
        cwd=REPOSITORY,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert completed.returncode == 0, completed.stderr
    warnings = [line for line in completed.stderr.splitlines() if WARNING in line]
    return json.loads(completed.stdout.strip().splitlines()[-1]), warnings


@pytest.fixture(scope="module")
def healthy_entry(tmp_path_factory):
    """(assembly, cache folder, key): the decay model compiled once by a fresh process."""
    folder = tmp_path_factory.mktemp("healing")
    path = write_decay(folder, "# cache healing tests\n")
    cache_folder = folder / "cache"
    report, warnings = run_fresh(path, cache_folder)
    assert report["from_cache"] is False and warnings == []
    return path, cache_folder, report["key"]


@pytest.fixture
def entry(healthy_entry, tmp_path, monkeypatch):
    """(assembly, cache folder, key): a copy of the healthy entry in this test's own cache."""
    path, template, key = healthy_entry
    cache_folder = tmp_path / "cache"
    shutil.copytree(template, cache_folder)
    monkeypatch.setenv("ACAUSAL_CACHE_DIR", str(cache_folder))
    return path, cache_folder, key


def numba_file(key: str, function: str, suffix: str) -> Path:
    """Numba's index or data file of one function of the generated module of ``key``."""
    (path,) = [
        p for p in cache.numba_files(key) if f".{function}-" in p.name and p.suffix == suffix
    ]
    return path


def edit_metadata(key: str, edit) -> None:
    _, metadata_path = cache.module_paths(key)
    metadata = json.loads(metadata_path.read_text())
    edit(metadata)
    metadata_path.write_text(json.dumps(metadata))


def cut_at_last_function(key: str, marker: Path) -> None:
    """Cut the module before its last numba function: the rest still parses."""
    module_path, _ = cache.module_paths(key)
    text = module_path.read_text()
    cut = text[: text.rindex("\n@njit")]
    compile(cut, "cut", "exec")
    module_path.write_text(cut)


def plant_code(key: str, marker: Path) -> None:
    """Append code that, if it ever ran, would leave ``marker`` behind."""
    module_path, _ = cache.module_paths(key)
    with module_path.open("a") as stream:
        stream.write(f"\nopen({str(marker)!r}, 'w').write('planted code ran')\n")


def garbage_index(key: str, marker: Path) -> None:
    numba_file(key, "rhs", ".nbi").write_bytes(b"garbage\x00\x01")


def garbage_data(key: str, marker: Path) -> None:
    numba_file(key, "rhs", ".nbc").write_bytes(b"garbage\x00\x01")


def garbage_unrecorded_index(key: str, marker: Path) -> None:
    """A garbage index the metadata has no hash of (numba wrote it elsewhere): numba fails to load it."""
    edit_metadata(key, lambda metadata: metadata.update(numba_sha256={}))
    garbage_index(key, marker)


def metadata_without_hash(key: str, marker: Path) -> None:
    """Metadata of the older format, which had no hash of the source."""
    edit_metadata(key, lambda metadata: metadata.pop("source_sha256"))


def unfinished_with_garbage_data(key: str, marker: Path) -> None:
    """No metadata (a compile killed before its end) and numba's data file damaged."""
    _, metadata_path = cache.module_paths(key)
    metadata_path.unlink()
    garbage_data(key, marker)


@pytest.mark.parametrize(
    ("damage", "reason"),
    [
        pytest.param(cut_at_last_function, "not the one compiled", id="module-cut-short"),
        pytest.param(plant_code, "not the one compiled", id="module-with-planted-code"),
        pytest.param(garbage_index, "not the one numba wrote", id="garbage-nbi"),
        pytest.param(garbage_data, "not the one numba wrote", id="garbage-nbc"),
        pytest.param(garbage_unrecorded_index, "loading it failed", id="garbage-unrecorded-nbi"),
        pytest.param(metadata_without_hash, "lacks source_sha256", id="metadata-without-hash"),
        pytest.param(unfinished_with_garbage_data, "loading it failed", id="unfinished-entry"),
    ],
)
def test_damaged_entry_heals_in_the_next_run(entry, tmp_path, damage, reason):
    """A damaged entry is removed and rebuilt once, with one warning; the run succeeds.

    The run after the damage builds the model again (``from_cache`` false) and
    warns once, naming the entry and what was wrong; its result is right; code
    planted in the module never runs. The run after that is served from the
    repaired entry without a warning.
    """
    path, cache_folder, key = entry
    marker = tmp_path / "planted-code-ran"
    damage(key, marker)

    healed, warnings = run_fresh(path, cache_folder)
    assert healed["key"] == key, "another key: was acausal/ edited meanwhile?"
    assert healed["from_cache"] is False
    assert len(warnings) == 1, warnings
    assert f"model_{key}" in warnings[0] and reason in warnings[0], warnings[0]
    np.testing.assert_allclose(healed["x"], np.exp(-2.0 * np.array(healed["time"])), rtol=1e-4)

    again, warnings = run_fresh(path, cache_folder)
    assert again["key"] == key, "another key: was acausal/ edited meanwhile?"
    assert again["from_cache"] is True
    assert warnings == []
    assert not marker.exists(), "code planted in the cached module ran"


def test_a_rebuild_that_fails_again_names_the_folder_to_delete(tmp_path, monkeypatch, caplog):
    """If the model still does not load after its entry was removed, the error says what to delete.

    It is one located line (the assembly's file) that names the cache folder,
    after one warning for the first failure, not a traceback.
    """
    monkeypatch.setenv("ACAUSAL_CACHE_DIR", str(tmp_path / "cache"))

    def failing_import(key, source):
        raise cache.DamagedEntry("loading it failed: as this test wants")

    monkeypatch.setattr(cache, "import_generated", failing_import)
    path = write_decay(tmp_path, "# a model that never loads\n")
    with caplog.at_level(logging.WARNING), pytest.raises(AcausalError) as raised:
        acausal.load(path).compile()
    message = str(raised.value)
    assert message.startswith(f"{path}: ") and "\n" not in message
    assert f"delete the cache folder {tmp_path / 'cache' / 'models'}" in message
    assert len([r for r in caplog.records if WARNING in r.getMessage()]) == 1


@pytest.mark.parametrize("way", ["read-only-folder", "parent-is-a-file"])
def test_unwritable_cache_folder_falls_back_to_a_temporary_one(tmp_path, monkeypatch, caplog, way):
    """A cache folder that cannot be written gives one warning and a temporary cache; the run works.

    A read-only folder does not stop root, so the same is also tried with a
    folder that cannot exist (its parent is a regular file).
    """
    if way == "read-only-folder":
        configured = tmp_path / "cache"
        configured.mkdir()
        configured.chmod(0o500)
        try:
            (configured / "probe").touch()
        except PermissionError:
            pass
        else:
            configured.chmod(0o700)
            pytest.skip("running as root, where a read-only folder can be written")
    else:
        (tmp_path / "file").write_text("a file, not a folder\n")
        configured = tmp_path / "file" / "cache"
    monkeypatch.setenv("ACAUSAL_CACHE_DIR", str(configured))
    try:
        with caplog.at_level(logging.WARNING):
            model = acausal.load(write_decay(tmp_path)).compile()
            result = model.simulate(0.5, sample_rate=10.0)
    finally:
        if configured.exists():
            configured.chmod(0o700)
    np.testing.assert_allclose(result["x"], np.exp(-2.0 * result.time), rtol=1e-4)
    warnings = [r.getMessage() for r in caplog.records if "cannot be written" in r.getMessage()]
    assert len(warnings) == 1 and str(configured) in warnings[0], warnings
    used = cache.cache_directory()
    assert used != configured
    assert (used / "models" / f"model_{model.metadata['key']}.json").exists()
