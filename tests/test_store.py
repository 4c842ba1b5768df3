"""The evaluation store: one row per key, budgets per study, survives kills, refuses bad files."""

from __future__ import annotations

import csv
import pickle
import random
import signal
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from acausal.errors import InputDataError
from acausal.optimise.store import SCHEMA_VERSION, Evaluation, EvaluationStore, Key

MODEL, SETTINGS = "model-a", "settings-a"


def evaluation(codes, model=MODEL, settings=SETTINGS, **fields) -> Evaluation:
    """A made-up evaluation whose content follows from its codes."""
    content = {
        "values": {f"x{i + 1}": 0.5 * code for i, code in enumerate(codes)},
        "results": {"fv": {"velocity": [0.1, 0.2], "force": [10.0 * c for c in codes]}},
        "objectives": {"eps_DF": float(sum(codes)), "eps_S": -1.5},
        "seconds": 0.25,
    }
    content.update(fields)
    return Evaluation(model, settings, tuple(codes), **content)


def row_count(path: Path, table: str = "evaluations") -> int:
    with sqlite3.connect(path) as connection:
        return connection.execute(f"SELECT count(*) FROM {table}").fetchone()[0]


@pytest.fixture
def path(tmp_path) -> Path:
    return tmp_path / "store.db"


@pytest.fixture
def store(path):
    with EvaluationStore(path) as store:
        yield store


def test_round_trip_through_a_closed_file(path):
    written = Evaluation(
        MODEL,
        SETTINGS,
        np.array([3, 1, 7], dtype=np.int64),  # codes straight from a pymoo population
        values={"x1": 0.25e-3, "x2": "51CrV4", "x3": 7.0},
        results={"psd": {"frequency": np.arange(3.0), "amplitude": np.float64(-3.5)}},
        objectives={"eps_DF": 0.0, "eps_PSD": -2.25},
        seconds=1.5,
        worker="node7:123",
    )
    with EvaluationStore(path) as store:
        (stored,) = store.record("paper", [written])
    assert isinstance(stored.id, int)
    with EvaluationStore(path) as store:
        found = store.lookup(MODEL, SETTINGS, [(3, 1, 7), (1, 1, 1)])
    assert list(found) == [(3, 1, 7)]
    again = found[(3, 1, 7)]
    assert again == stored
    assert again.codes == (3, 1, 7) and all(type(code) is int for code in again.codes)
    assert again.values == {"x1": 0.25e-3, "x2": "51CrV4", "x3": 7.0}
    assert again.results == {"psd": {"frequency": [0.0, 1.0, 2.0], "amplitude": -3.5}}
    assert again.objectives == {"eps_DF": 0.0, "eps_PSD": -2.25}
    assert (again.status, again.message, again.seconds) == ("ok", None, 1.5)
    assert (again.created, again.worker) == (written.created, "node7:123")


def test_float_codes_are_refused():
    with pytest.raises(TypeError):
        evaluation((1.0, 2.0))


def test_the_same_key_recorded_twice_is_stored_once(store, path):
    first = evaluation((1, 2))
    stored = store.record("paper", [first, first])
    assert stored[0].id == stored[1].id
    # A second simulation of the same design changes nothing: the existing row is returned.
    (again,) = store.record("paper", [evaluation((1, 2), objectives={"eps_DF": 99.0})])
    assert again == stored[0] and again.objectives["eps_DF"] == 3.0
    assert row_count(path) == 1
    assert store.simulated_count("paper") == 1
    with sqlite3.connect(path) as connection, pytest.raises(sqlite3.IntegrityError):
        connection.execute("INSERT INTO evaluations SELECT * FROM evaluations")


keys = st.tuples(
    st.sampled_from(["model-a", "model-b"]),
    st.sampled_from(["settings-a", "settings-b"]),
    st.tuples(st.integers(1, 3), st.integers(1, 3)),
)
batches = st.lists(
    st.tuples(st.sampled_from(["one", "two"]), st.lists(keys, max_size=8)), max_size=6
)


@given(batches)
def test_a_store_holds_each_distinct_key_once(batches):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "store.db"
        with EvaluationStore(path) as store:
            for study, batch in batches:
                store.record(study, [evaluation(codes, m, s) for m, s, codes in batch])
            for study in ("one", "two"):
                requested = [Key(*key) for name, batch in batches if name == study for key in batch]
                first_requests = list(dict.fromkeys(requested))
                assert store.simulated_count(study) == len(first_requests)
                assert [e.key for e in store.evaluations(study)] == first_requests
        distinct = {key for _, batch in batches for key in batch}
        assert row_count(path) == len(distinct)


def test_the_budget_counts_only_designs_simulated_for_the_study(path):
    with EvaluationStore(path) as store:
        store.record("first", [evaluation((1, 1)), evaluation((1, 2)), evaluation((1, 3))])
    # An interruption: the second study starts in a new process, on the same file.
    with EvaluationStore(path) as store:
        wanted = [(1, 2), (1, 3), (2, 2)]
        hits = store.lookup(MODEL, SETTINGS, wanted)
        assert set(hits) == {(1, 2), (1, 3)}
        store.link("second", [hits[codes].key for codes in wanted if codes in hits])
        misses = [codes for codes in wanted if codes not in hits]
        store.record("second", [evaluation(codes) for codes in misses])
        # Linking again, or linking a design the study simulated itself, costs nothing more.
        store.link("second", [hits[(1, 2)].key])
        store.link("first", [hits[(1, 2)].key])
    with EvaluationStore(path) as store:
        assert store.simulated_count("first") == 3 and store.reused_count("first") == 0
        assert store.simulated_count("second") == 1 and store.reused_count("second") == 2
        assert [e.codes for e in store.evaluations("second")] == wanted
        assert [e.codes for e in store.evaluations("first")] == [(1, 1), (1, 2), (1, 3)]
        assert store.simulated_count("never run") == 0 and store.evaluations("never run") == []
    assert row_count(path) == 4


def test_a_design_first_reused_then_simulated_counts(store):
    (shared,) = store.record("first", [evaluation((5,))])
    store.link("second", [shared.key])
    store.record("second", [evaluation((5,))])
    assert store.simulated_count("second") == 1 and store.reused_count("second") == 0


def test_linking_an_unknown_design_links_nothing(store):
    (known,) = store.record("first", [evaluation((1,))])
    with pytest.raises(KeyError, match="1 design"):
        store.link("second", [known.key, Key(MODEL, SETTINGS, (9,))])
    assert store.evaluations("second") == []


def test_another_model_or_settings_hash_is_another_key(store, path):
    store.record(
        "study",
        [
            evaluation((1, 2)),
            evaluation((1, 2), model="model-b"),
            evaluation((1, 2), settings="settings-b"),
        ],
    )
    assert row_count(path) == 3
    assert store.simulated_count("study") == 3
    for model, settings in [(MODEL, SETTINGS), ("model-b", SETTINGS), (MODEL, "settings-b")]:
        (found,) = store.lookup(model, settings, [(1, 2)]).values()
        assert (found.model_hash, found.settings_hash) == (model, settings)
    assert store.lookup("model-c", SETTINGS, [(1, 2)]) == {}


def test_a_failed_evaluation_is_kept_with_its_message_and_counts(store, tmp_path):
    failed = evaluation(
        (2, 2),
        results={},
        objectives={},
        status="failed",
        message="integrator failed at t = 0.31 s",
        seconds=4.0,
    )
    store.record("study", [evaluation((1, 1)), failed])
    found = store.lookup(MODEL, SETTINGS, [(2, 2)])[(2, 2)]
    assert (found.status, found.message, found.objectives) == (
        "failed",
        "integrator failed at t = 0.31 s",
        {},
    )
    assert store.simulated_count("study") == 2
    with pytest.raises(ValueError, match="message"):
        evaluation((3, 3), status="failed")
    with pytest.raises(ValueError, match="status"):
        evaluation((3, 3), status="crashed")


def test_evaluations_csv(store, tmp_path):
    store.record("study", [evaluation((2, 1)), evaluation((1, 3))])
    store.record(
        "study",
        [evaluation((3, 3), objectives={}, status="failed", message="no convergence")],
    )
    store.record("other study", [evaluation((4, 4))])
    target = tmp_path / "out" / "evaluations.csv"
    store.export_csv("study", target, ["x1", "x2"], ["eps_DF", "eps_S"])
    with target.open(newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert list(rows[0]) == [
        *("x1", "x2", "value_x1", "value_x2", "eps_DF", "eps_S", "status", "seconds")
    ]
    assert [(r["x1"], r["x2"], r["status"]) for r in rows] == [
        ("2", "1", "ok"),
        ("1", "3", "ok"),
        ("3", "3", "failed"),
    ]
    assert (rows[0]["value_x1"], rows[0]["eps_DF"], rows[0]["seconds"]) == ("1.0", "3.0", "0.25")
    assert (rows[2]["eps_DF"], rows[2]["eps_S"]) == ("", "")
    assert sorted(p.name for p in target.parent.iterdir()) == ["evaluations.csv"]
    with pytest.raises(ValueError, match="2 codes"):
        store.export_csv("study", target, ["x1"], ["eps_DF"])


def test_a_pickled_store_reopens_by_path(store, path):
    store.record("study", [evaluation((1,))])
    driver = {"algorithm": "nsga2", "store": store}  # as sent to a worker process
    payload = pickle.dumps(driver)
    assert b"sqlite3" not in payload
    copy = pickle.loads(payload)["store"]
    try:
        assert copy.path == store.path
        copy.record("study", [evaluation((2,))])
        assert store.simulated_count("study") == 2
    finally:
        copy.close()
    store.close()
    store.close()  # closing twice is harmless


def test_a_file_that_is_not_sqlite_is_refused(path):
    path.write_text("x1,x2\n1,2\n")
    with pytest.raises(InputDataError, match="not an SQLite file") as raised:
        EvaluationStore(path)
    assert str(raised.value).startswith(f"{path}: ")
    assert path.read_text() == "x1,x2\n1,2\n"


@pytest.mark.parametrize("damage", ["header page", "data page", "truncated"])
def test_a_damaged_store_is_refused(path, damage):
    with EvaluationStore(path) as store:
        store.record("study", [evaluation((i,), results={"t": list(range(60))}) for i in range(40)])
    data = bytearray(path.read_bytes())
    if damage == "header page":
        data[100:4096] = b"\xff" * (4096 - 100)
    elif damage == "data page":
        data[8192:12288] = b"\xff" * 4096
    else:
        del data[len(data) // 2 :]
    path.write_bytes(bytes(data))
    with pytest.raises(InputDataError, match="is damaged") as raised:
        EvaluationStore(path)
    assert str(raised.value).startswith(f"{path}: ")
    assert "\n" not in str(raised.value)


def test_a_foreign_sqlite_file_is_refused_and_left_untouched(path):
    with sqlite3.connect(path) as connection:
        connection.execute("CREATE TABLE measurements (time REAL, force REAL)")
    before = path.read_bytes()
    with pytest.raises(InputDataError, match="not an acausal evaluation store") as raised:
        EvaluationStore(path)
    assert str(path) in str(raised.value)
    assert path.read_bytes() == before


def test_a_newer_schema_is_refused(path):
    EvaluationStore(path).close()
    with sqlite3.connect(path) as connection:
        connection.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
    with pytest.raises(InputDataError, match="newer acausal") as raised:
        EvaluationStore(path)
    assert str(path) in str(raised.value)


WRITER = """
import random
import sys

from acausal.optimise.store import Evaluation, EvaluationStore

store = EvaluationStore(sys.argv[1])
rng = random.Random(int(sys.argv[2]))
while True:
    batch = [
        Evaluation("m", "s", (rng.randrange(40), rng.randrange(40)), {}, {"t": [0.5] * 300}, {})
        for _ in range(rng.randint(1, 5))
    ]
    for stored in store.record("crash", batch):
        print(stored.id, *stored.codes)  # only after the commit
    sys.stdout.flush()
"""


def test_a_writer_killed_at_random_moments_loses_and_repeats_nothing(tmp_path, path):
    script = tmp_path / "writer.py"
    script.write_text(WRITER)
    moments = random.Random(4)
    committed: dict[int, tuple[int, ...]] = {}
    errors = tmp_path / "writer.stderr"
    for run in range(4):
        with errors.open("w") as stderr:
            writer = subprocess.Popen(
                [sys.executable, str(script), str(path), str(run)],
                stdout=subprocess.PIPE,
                stderr=stderr,
                text=True,
            )
        first = writer.stdout.readline()  # the first commit is done
        time.sleep(moments.uniform(0.0, 0.15))
        writer.send_signal(signal.SIGKILL)
        # Read through the same buffer as readline (communicate would skip what it holds).
        output = writer.stdout.read()
        writer.stdout.close()
        writer.wait()
        assert first, errors.read_text()
        assert writer.returncode == -signal.SIGKILL, errors.read_text()
        # A line cut by the kill has no newline yet: it was not reported.
        for line in (first + output).split("\n")[:-1]:
            identifier, *codes = map(int, line.split())
            assert committed.setdefault(identifier, tuple(codes)) == tuple(codes)

        with sqlite3.connect(path) as connection:
            assert connection.execute("PRAGMA integrity_check").fetchall() == [("ok",)]
            rows, distinct = connection.execute(
                "SELECT count(*), count(DISTINCT model_hash || settings_hash || codes)"
                " FROM evaluations"
            ).fetchone()
        assert rows == distinct
        with EvaluationStore(path) as store:
            found = store.lookup("m", "s", committed.values())
            assert {e.id: e.codes for e in found.values()} == committed
            assert store.simulated_count("crash") == rows
