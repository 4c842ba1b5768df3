"""The whole command line under random damage: a clean exit or one located error, nothing else.

Hypothesis damages the shipped inputs (assemblies, a ``--set-file``, a road
profile CSV, a measurement set, a study) the way a careless editor or a bad copy
does: lines deleted, repeated, swapped or re-indented, values and keys replaced
by hostile ones, the text cut short or sprinkled with stray bytes. Each damaged
input goes through its subcommand with small budgets. Accepted outcomes are
exit 0, or exit 1 (the tool's error) or 2 (a bad option value) with exactly one
``error:`` line that names a file, an option or a component. A traceback, an
exit with any other status, a worker that dies, a run longer than
:data:`TIME_LIMIT` or an allocation beyond :data:`MEMORY_HEADROOM_MB` of address
space (the worker runs capped) fails the example.
"""

from __future__ import annotations

import json
import os
import selectors
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import acausal
from acausal.procedures import run_procedure
from acausal.procedures.force_velocity import write_force_velocity_csv
from bench.diagnosis_bench import BASELINE, MEASUREMENT, TRUTH, VELOCITIES

REPOSITORY = Path(__file__).resolve().parent.parent
EXAMPLES = REPOSITORY / "assemblies" / "examples"
WORKER = Path(__file__).with_name("cli_fuzz_worker.py")
#: Seconds one command line may take: a cold compile of a damaged assembly included.
TIME_LIMIT = 240.0
#: Address space a command may take beyond what the imports took.
MEMORY_HEADROOM_MB = 1500
#: An error line longer than this echoes too much of its input.
LONGEST_ERROR = 800

HOSTILE_VALUES = [
    "0",
    "-1",
    "-0.0",
    "1e308",
    "1e-320",
    ".nan",
    ".inf",
    "-.inf",
    "true",
    "no",
    "null",
    "''",
    '"' + "x" * 3000 + '"',
    "[]",
    "{}",
    "[1, 2",
    "*nowhere",
    "&anchor [*anchor]",
    "!!python/object/apply:os.system ['true']",
    '"a\\nb"',
    "0x1F",
    "2026-12-22",
    "a: b: c",
    "- item",
    "'..'",
    "/dev/zero",
    "../../../../etc/hostname",
]
HOSTILE_KEYS = ["x", "<<", "? [a]", "1", "true", "a.b", "a b", "'\\n'", "k" * 300, "é"]
HOSTILE_CELLS = ["", "nan", "inf", "-inf", "1e400", "abc", "-", "1;2", '"', "0x10", " 1 ", "1,2"]


def _damage_lines(draw, lines: list[str], replacements: list[str]) -> list[str]:
    """One random edit of a text's lines, as a careless editor or a bad copy makes it."""
    if not lines:
        return [draw(st.sampled_from(replacements)) + "\n"]
    index = draw(st.integers(0, len(lines) - 1))
    kind = draw(
        st.sampled_from(
            ["delete", "repeat", "swap", "indent", "value", "key", "cut", "insert", "bytes"]
        )
    )
    line = lines[index]
    if kind == "delete":
        return lines[:index] + lines[index + 1 :]
    if kind == "repeat":
        return lines[: index + 1] + [line] + lines[index + 1 :]
    if kind == "swap":
        other = draw(st.integers(0, len(lines) - 1))
        lines = list(lines)
        lines[index], lines[other] = lines[other], lines[index]
        return lines
    if kind == "indent":
        shifted = "  " + line if draw(st.booleans()) else line[2:] if line[:2] == "  " else line
        return lines[:index] + [shifted] + lines[index + 1 :]
    if kind in ("value", "key"):
        separator = ": " if ": " in line else ","
        head, found, tail = line.partition(separator)
        if not found:
            return lines[:index] + [draw(st.sampled_from(replacements)) + "\n"] + lines[index + 1 :]
        if kind == "value":
            tail = draw(st.sampled_from(replacements)) + "\n"
        else:
            indent = head[: len(head) - len(head.lstrip())]
            head = indent + draw(st.sampled_from(HOSTILE_KEYS))
        return lines[:index] + [head + found + tail] + lines[index + 1 :]
    if kind == "cut":
        cut = draw(st.integers(0, len(line)))
        return lines[:index] + [line[:cut]]
    if kind == "insert":
        text = draw(st.text(min_size=1, max_size=12))
        at = draw(st.integers(0, len(line)))
        return lines[:index] + [line[:at] + text + line[at:]] + lines[index + 1 :]
    # Stray bytes: a file that is not UTF-8 (or has control characters) at one spot.
    garbage = draw(st.binary(min_size=1, max_size=4)).decode("utf-8", "surrogateescape")
    return lines[:index] + [garbage + line] + lines[index + 1 :]


@st.composite
def damaged(draw, text: str, replacements: list[str] = HOSTILE_VALUES) -> bytes:
    """``text`` with one to three random edits, as the bytes of a file."""
    lines = text.splitlines(keepends=True)
    for _ in range(draw(st.integers(1, 3))):
        lines = _damage_lines(draw, lines, replacements)
    return "".join(lines).encode("utf-8", "surrogateescape")


class Worker:
    """The memory-capped worker process, restarted after it dies or is killed."""

    def __init__(self):
        self.process = None

    def _start(self):
        self.process = subprocess.Popen(
            [sys.executable, str(WORKER), str(MEMORY_HEADROOM_MB)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
            cwd=REPOSITORY,
            env={**os.environ, "PYTHONPATH": str(REPOSITORY)},
        )

    def run(self, argv: list[str], cwd: Path) -> dict:
        """Run ``acausal ARGV`` in ``cwd``: the worker's reply, or what went wrong."""
        if self.process is None or self.process.poll() is not None:
            self._start()
        self.process.stdin.write(json.dumps({"argv": argv, "cwd": str(cwd)}) + "\n")
        self.process.stdin.flush()
        selector = selectors.DefaultSelector()
        selector.register(self.process.stdout, selectors.EVENT_READ)
        deadline = time.monotonic() + TIME_LIMIT
        while (left := deadline - time.monotonic()) > 0:
            if not selector.select(timeout=left):
                break
            line = self.process.stdout.readline()
            if not line:
                self.process = None
                return {"died": True}
            if line.startswith("@@acausal-fuzz-reply "):
                return json.loads(line.split(" ", 1)[1])
        self.stop()
        return {"hung": True}

    def stop(self):
        if self.process is not None:
            self.process.kill()
            self.process.wait()
            self.process = None


@pytest.fixture(scope="module")
def worker():
    process = Worker()
    yield process
    process.stop()


def assert_clean(reply: dict, argv: list[str], inputs: dict[str, bytes]) -> None:
    """Exit 0, one located error line, or argparse's usage error; nothing else."""
    shown = {name: data[:400] for name, data in inputs.items()}
    case = f"acausal {' '.join(a[:100] for a in argv)} with {shown}"
    assert not reply.get("hung"), f"no answer within {TIME_LIMIT} s: {case}"
    assert not reply.get("died"), f"the worker died: {case}"
    assert reply["traceback"] is None, f"traceback on {case}:\n{reply['traceback']}"
    code, stderr = reply["code"], reply["stderr"]
    event(f"exit {code}")  # --hypothesis-show-statistics: how many damaged inputs still ran
    assert code in (0, 1, 2), f"exit {code}: {case}\n{stderr}"
    if code == 0:
        return
    # Exit 1 is the tool's error, 2 a bad option value: either way one line that says where.
    errors = [line for line in stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1, f"not one error line: {case}\n{stderr}"
    error = errors[0]
    assert len(error) <= LONGEST_ERROR, f"an error of {len(error)} characters: {case}"
    names = [*inputs, "--", "argument", "component '", ".yaml", ".csv"]
    assert any(name in error for name in names), f"an error that names nothing: {error}"


def write_inputs(folder: Path, files: dict[str, bytes]) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for name, data in files.items():
        (folder / name).write_bytes(data)


FUZZ = settings(
    max_examples=3 * settings.default.max_examples,
    # The same examples on every CI run (a frozen seed); other profiles explore anew.
    derandomize=os.environ.get("HYPOTHESIS_PROFILE", "ci") == "ci",
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
FEW = settings(FUZZ, max_examples=max(4, settings.default.max_examples // 2))
ASSEMBLIES = {
    name: (EXAMPLES / name).read_text()
    for name in ("two_masses.yaml", "pendulum.yaml", "suspension_stage.yaml")
}


@FUZZ
@given(data=st.data(), name=st.sampled_from(sorted(ASSEMBLIES)))
def test_check_of_a_damaged_assembly_is_clean(worker, tmp_path_factory, data, name):
    folder = tmp_path_factory.mktemp("check")
    files = {name: data.draw(damaged(ASSEMBLIES[name]), label=name)}
    write_inputs(folder, files)
    argv = ["check", name]
    assert_clean(worker.run(argv, folder), argv, files)


ROAD = "time,road_height\n" + "".join(f"{0.01 * k:.2f},{0.001 * k:.3f}\n" for k in range(21))
SET_FILE = "suspension.body.m: 280.0\ntyre.c: 1.5e5\nwheel.m: 30\n"
STOP_TIMES = ["0.2", "0", "-1", "nan", "inf", "1e9", "1e-9", "abc"]
SAMPLE_RATES = ["200", "0", "-5", "nan", "1e12", "true"]
SETTINGS_GIVEN = ["tyre.c=2e5", "wheel.m=0", "wheel.m=-3", "wheel.m=nan", "nothing.m=1", "=", "x"]


@FUZZ
@given(
    data=st.data(),
    damage=st.sampled_from(["road.csv", "settings.yaml", "arguments"]),
    stop_time=st.sampled_from(STOP_TIMES),
    sample_rate=st.sampled_from(SAMPLE_RATES),
    given_setting=st.sampled_from(SETTINGS_GIVEN),
)
def test_simulate_with_damaged_inputs_is_clean(
    worker, tmp_path_factory, data, damage, stop_time, sample_rate, given_setting
):
    folder = tmp_path_factory.mktemp("simulate")
    files = {"road.csv": ROAD.encode(), "settings.yaml": SET_FILE.encode()}
    if damage == "road.csv":
        files["road.csv"] = data.draw(damaged(ROAD, HOSTILE_CELLS), label="road.csv")
    elif damage == "settings.yaml":
        files["settings.yaml"] = data.draw(damaged(SET_FILE), label="settings.yaml")
    write_inputs(folder, files)
    argv = ["simulate", str(EXAMPLES / "quarter_car.yaml"), "--input", "road_height=road.csv"]
    argv += ["--set-file", "settings.yaml", "--out", "out"]
    if damage == "arguments":
        argv += ["--stop-time", stop_time, "--sample-rate", sample_rate, "--set", given_setting]
    else:
        argv += ["--stop-time", "0.2"]
    assert_clean(worker.run(argv, folder), argv, files)


@pytest.fixture(scope="module")
def measurement_files(tmp_path_factory) -> dict[str, str]:
    """The fast-tier bench's measurement set of the damper with seal friction (F_c = 5 N)."""
    folder = tmp_path_factory.mktemp("truth")
    (folder / "truth.yaml").write_text(TRUTH)
    truth = acausal.load(folder / "truth.yaml").compile()
    parameters = {"damper.d": 1030.0, "seal.coulomb": 5.0, "seal.static": 6.5}
    table = run_procedure(truth, "fv", parameters=parameters, velocities=VELOCITIES)
    noise = np.random.default_rng(0)
    for direction in ("rebound", "compression"):
        table[direction] = [f * (1.0 + 0.01 * noise.normal()) for f in table[direction]]
    write_force_velocity_csv(table, folder / "fv.csv")
    return {
        "baseline.yaml": BASELINE,
        "measurement.yaml": MEASUREMENT,
        "fv.csv": (folder / "fv.csv").read_text(),
    }


@FEW
@given(
    data=st.data(),
    command=st.sampled_from(["calibrate", "diagnose"]),
    damage=st.sampled_from(["baseline.yaml", "measurement.yaml", "fv.csv"]),
)
def test_calibrate_and_diagnose_of_a_damaged_measurement_set_are_clean(
    worker, tmp_path_factory, measurement_files, data, command, damage
):
    folder = tmp_path_factory.mktemp(command)
    replacements = HOSTILE_CELLS if damage.endswith(".csv") else HOSTILE_VALUES
    files = {name: text.encode() for name, text in measurement_files.items()}
    files[damage] = data.draw(damaged(measurement_files[damage], replacements), label=damage)
    write_inputs(folder / "set", files)
    if command == "calibrate":
        argv = ["calibrate", "set", "--parameters", "damper.d=500:2000", "--out", "calibrated.yaml"]
    else:
        argv = ["diagnose", "set", "--effects", "friction", "--workers", "1", "--out", "report"]
    assert_clean(worker.run(argv, folder), argv, files)


def _small_study() -> str:
    """The paper's x1–x4 study with absolute paths and a 2 s NVH record, as text."""
    studies = REPOSITORY / "assemblies" / "studies"
    study = yaml.safe_load((studies / "paper_x1_x4.yaml").read_text())
    for key in ("assembly", "design_space", "reference"):
        study[key] = str((studies / study[key]).resolve())
    study["procedures"]["nvh"] = {"duration": 2}
    study["algorithm"]["population"] = 4
    return yaml.safe_dump(study, sort_keys=False)


@FEW
@given(data=st.data())
def test_optimize_of_a_damaged_study_is_clean(worker, tmp_path_factory, data):
    folder = tmp_path_factory.mktemp("optimize")
    study = _small_study()
    files = {"study.yaml": data.draw(damaged(study), label="study.yaml")}
    write_inputs(folder, files)
    argv = ["optimize", "study.yaml", "--budget", "2", "--workers", "1", "--out", "out"]
    assert_clean(worker.run(argv, folder), argv, files)
