"""Resuming a study: a kill loses only the designs in flight, and a checkpoint is data, never code.

The study is test_study's isolator (its procedure appends a line to
``ISOLATOR_LOG`` for every simulation that ran to its end, so a test can count
what was simulated again after a kill).
"""

from __future__ import annotations

import contextlib
import itertools
import json
import os
import pickle
import random
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest
import test_study
from test_study import BUDGET, design_key, run

from acausal.cli import main
from acausal.errors import InputDataError
from acausal.optimise.evaluator import chunks
from acausal.optimise.front import study_front
from acausal.optimise.runner import run_study
from acausal.optimise.store import EvaluationStore
from acausal.optimise.study import load_study

study_file = test_study.study_file

CHILD = (
    "import sys; sys.path.insert(0, {tests!r}); import test_study; "
    "from acausal.cli import main; sys.exit(main({argv!r}))"
)
SIMULATED = (
    "SELECT e.codes FROM study_evaluations l JOIN evaluations e ON e.id = l.evaluation"
    " WHERE l.study = ? AND l.reused = 0"
)
#: Worker processes of each killed run in turn: in process, a pool of two, in process.
KILLED_RUNS = (1, 2, 1)
POPULATION = 8  # the isolator study's


def in_flight_limit(workers: int) -> int:
    """At most this many finished designs are not yet committed: one per worker's chunk."""
    return 1 if workers == 1 else workers * len(chunks(list(range(POPULATION)), workers)[0])


def committed(out: Path, study_id: str) -> list[tuple[int, ...]]:
    """The designs the store holds as simulated for the study (read beside a running writer)."""
    path = out / "evaluations.sqlite"
    if not path.exists():
        return []
    with sqlite3.connect(path, timeout=30) as connection:
        try:
            rows = connection.execute(SIMULATED, (study_id,)).fetchall()
        except sqlite3.OperationalError:  # the tables are not created yet
            return []
    return [tuple(json.loads(codes)) for (codes,) in rows]


def start(study_file: Path, out: Path, workers: int, resume: bool, log: Path, errors):
    argv = ["optimize", str(study_file), "--out", str(out), "--workers", str(workers)]
    script = CHILD.format(tests=str(Path(__file__).parent), argv=argv + ["--resume"] * resume)
    return subprocess.Popen(
        [sys.executable, "-c", script],
        env={**os.environ, "ISOLATOR_DELAY": "0.1", "ISOLATOR_LOG": str(log)},
        stdout=subprocess.DEVNULL,
        stderr=errors,
        start_new_session=True,  # its pool's workers die with it
    )


def simulations(log: Path, skip: int, designs: dict) -> list[tuple[int, ...]]:
    """The designs simulated to their end after the first ``skip`` lines of the log."""
    lines = log.read_text().splitlines() if log.exists() else []
    return [designs[line] for line in lines[skip:]]


def test_kill_9_at_random_moments_loses_only_the_designs_in_flight(
    study_file, tmp_path, monkeypatch
):
    study, store, whole = run(study_file, tmp_path / "whole")
    designs = {
        design_key(study.overrides(codes)): codes
        for codes in itertools.product(*(range(1, levels + 1) for levels in study.levels))
    }
    out, log = tmp_path / "killed", tmp_path / "simulations.log"
    moments = random.Random(16)
    seen, again = 0, []
    before: list[tuple[int, ...]] = []
    simulated_ever: set[tuple[int, ...]] = set()
    for index, workers in enumerate(KILLED_RUNS):
        with (tmp_path / f"run{index}.stderr").open("w") as errors:
            child = start(study_file, out, workers, index > 0, log, errors)
        try:
            deadline = time.monotonic() + 60
            while len(committed(out, whole.study_id)) == len(before) and child.poll() is None:
                assert time.monotonic() < deadline, "no design was committed within a minute"
                time.sleep(0.02)
            time.sleep(moments.uniform(0.0, 0.6))
        finally:
            with contextlib.suppress(ProcessLookupError):  # it ended by itself: said below
                os.killpg(child.pid, signal.SIGKILL)
            child.wait()
        assert child.returncode == -signal.SIGKILL, (tmp_path / f"run{index}.stderr").read_text()
        after = committed(out, whole.study_id)
        finished = simulations(log, seen, designs)
        seen += len(finished)
        # Nothing committed is lost, repeated or simulated again: only what was in flight.
        assert after[: len(before)] == before and len(set(after)) == len(after)
        assert not set(finished) & set(before) and max(Counter(finished).values(), default=1) == 1
        lost = set(finished) - set(after)
        assert len(lost) <= in_flight_limit(workers), (index, workers, lost)
        again.append(len(set(finished) & simulated_ever))
        simulated_ever |= set(finished)
        before = after
    monkeypatch.setenv("ISOLATOR_LOG", str(log))
    _, killed_store, resumed = run(study_file, out, resume=True)
    finished = simulations(log, seen, designs)
    assert not set(finished) & set(before) and len(set(finished)) == len(finished)
    again.append(len(set(finished) & simulated_ever))
    assert resumed.simulated == BUDGET and resumed.simulated_now == BUDGET - len(before)
    # The interrupted search is the uninterrupted one: same designs, same front.
    stored = [e.codes for e in killed_store.evaluations(resumed.study_id)]
    assert len(stored) == len(set(stored))
    assert sorted(stored) == sorted(e.codes for e in store.evaluations(whole.study_id))
    fronts = [
        sorted(e.codes for e in study_front(s.evaluations(r.study_id), study.objectives))
        for s, r in ((store, whole), (killed_store, resumed))
    ]
    assert fronts[0] == fronts[1]
    print(f"designs simulated again after each of {len(KILLED_RUNS)} kills: {again[1:]}")


class Planted:
    """A pickle that makes a folder when it is loaded."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return os.mkdir, (str(self.marker),)


def checkpoint_variants(record: dict, unevaluated: list[int]) -> dict[str, bytes]:
    """Damaged, foreign and hostile versions of a valid checkpoint ``record``."""

    def changed(**fields) -> bytes:
        return json.dumps({**record, **fields}).encode()

    member = record["members"][0]
    return {
        "garbage": b"\x80\x04\x95garbage",
        "not a mapping": b"[1, 2, 3]",
        "deeply nested": b"[" * 100_000,
        "another study": changed(study="other/0123/4567"),
        "another seed": changed(seed=record["seed"] + 1),
        "a boolean count": changed(generations=True),
        "a code out of range": changed(members=[{**member, "codes": [99, 1, 1]}]),
        "a design never evaluated": changed(members=[{**member, "codes": unevaluated}]),
        "an attribute that is not the survival's": changed(
            members=[{**member, "attributes": {"F": [0.0, 0.0]}}]
        ),
        "a random state of another generator": changed(
            random_state={"bit_generator": "MT19937", "state": {"key": [1], "pos": 0}}
        ),
    }


def test_a_checkpoint_is_json_and_a_bad_one_is_ignored_with_a_warning(study_file, tmp_path, capsys):
    first = tmp_path / "first"
    study, store, done = run(study_file, first, budget=10)
    record = json.loads((first / "checkpoint.json").read_text())
    assert record["study"] == done.study_id and record["generations"] == done.generations
    stored = {e.codes for e in store.evaluations(done.study_id)}
    store.close()
    space = itertools.product(*(range(1, levels + 1) for levels in study.levels))
    unevaluated = list(next(codes for codes in space if codes not in stored))
    capsys.readouterr()
    for name, content in checkpoint_variants(record, unevaluated).items():
        out = tmp_path / name.replace(" ", "_")
        out.mkdir()
        (out / "evaluations.sqlite").write_bytes((first / "evaluations.sqlite").read_bytes())
        (out / "checkpoint.json").write_bytes(content)
        _, again, resumed = run(study_file, out, budget=12, resume=True)
        again.close()
        warning = capsys.readouterr().err
        assert warning.count("\n") == 1, (name, warning)
        assert warning.startswith(f"{out / 'checkpoint.json'}: warning: the checkpoint is ignored")
        # Warm-started from the store instead: nothing simulated again.
        assert (resumed.simulated, resumed.simulated_now) == (12, 2), name
        assert json.loads((out / "checkpoint.json").read_text())["generations"] > 0


def test_a_planted_pickle_is_never_loaded(study_file, tmp_path, capsys):
    out, marker = tmp_path / "out", tmp_path / "payload-ran"
    run(study_file, out, budget=10)[1].close()
    (out / "checkpoint.json").unlink()
    (out / "checkpoint.pkl").write_bytes(pickle.dumps(Planted(marker)))
    capsys.readouterr()
    assert main(["optimize", str(study_file), "--budget", "12", "--out", str(out), "--resume"]) == 0
    assert not marker.exists()
    captured = capsys.readouterr()
    assert f"{out / 'checkpoint.pkl'}: warning: the checkpoint is a pickle" in captured.err
    assert "12 designs simulated for the study (2 now, " in captured.out


@pytest.mark.parametrize(
    "arguments",
    [
        ["--budget", "-3"],
        ["--budget", "0"],
        ["--budget", "nan"],
        ["--budget", "inf"],
        ["--budget", "1.5"],
        ["--budget", "true"],
        ["--workers", "0"],
        ["--workers", "-2"],
    ],
)
def test_bad_counts_are_refused_before_anything_runs(study_file, tmp_path, capsys, arguments):
    out = tmp_path / "out"
    assert main(["optimize", str(study_file), "--out", str(out), *arguments]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and arguments[0] in error and repr(arguments[1]) in error
    assert not out.exists() and test_study.CALLS["count"] == 0


def test_an_unwritable_output_folder_or_store_folder_is_refused_before_the_compute(
    study_file, tmp_path, capsys
):
    occupied = tmp_path / "a file"
    occupied.write_text("")
    for option, value in (("--out", occupied), ("--db", occupied / "evaluations.sqlite")):
        command = ["optimize", str(study_file), "--out", str(tmp_path / "out"), option, str(value)]
        assert main(command) == 1
        error = capsys.readouterr().err
        assert error.count("\n") == 1 and f"named by {option}" in error, error
    assert test_study.CALLS["count"] == 0


def test_outputs_that_fail_at_the_end_lose_nothing(study_file, tmp_path, capsys, monkeypatch):
    from acausal.optimise import front

    out = tmp_path / "out"
    write_outputs = front.write_outputs
    full = {"everywhere": False}

    def full_disk(study, store, study_id, folder):
        if Path(folder) == out or full["everywhere"]:
            raise OSError(28, "No space left on device")
        return write_outputs(study, store, study_id, folder)

    monkeypatch.setattr(front, "write_outputs", full_disk)
    assert main(["optimize", str(study_file), "--budget", "10", "--out", str(out)]) == 0
    captured = capsys.readouterr()
    (fallback,) = {path.parent for path in map(Path, captured.out.split("wrote ")[1].split(", "))}
    shutil.rmtree(fallback)
    assert fallback != out and fallback.name.startswith("acausal-optimize-")
    assert f"cannot write to {out} (No space left on device): the results are in" in captured.err
    # The fallback full as well: the message names the store that keeps every evaluation.
    full["everywhere"] = True
    assert main(["optimize", str(study_file), "--budget", "10", "--out", str(out), "--resume"]) == 1
    captured = capsys.readouterr()
    assert "10 designs simulated for the study (0 now, " in captured.out
    (error,) = [line for line in captured.err.splitlines() if "error" in line]
    assert error.startswith("error: ") and "Traceback" not in captured.err
    assert f"every evaluation is kept in the store {out / 'evaluations.sqlite'}" in error
    shutil.rmtree(error.split(" nor to ")[1].split(" (")[0])


@pytest.mark.parametrize(("option", "value"), [("workers", 0), ("workers", True), ("budget", 2.5)])
def test_the_python_api_refuses_bad_counts_before_compiling(study_file, tmp_path, option, value):
    study, refused = load_study(study_file), f"--{option} {value!r}: give a whole number"
    with (
        EvaluationStore(tmp_path / "store.sqlite") as store,
        pytest.raises(InputDataError, match=refused),
    ):
        run_study(study, tmp_path, store, **{option: value}, progress=False)
    assert test_study.CALLS["count"] == 0
