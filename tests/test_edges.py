"""Values at the edges: refused before any compute, with one line naming the option.

Zero, negative, NaN, infinite and true/false values where they mean nothing; runs
and records too large to hold; measurement sets in the wrong unit; misspelt
effects; output folders that cannot be written (checked first) and a failure at
the end (the result kept elsewhere).
"""

from __future__ import annotations

import importlib
import json
import math
from pathlib import Path

import pytest
from conftest import EXAMPLES
from test_calibrate import TINY_DAMPER, measured_set, record_lines

import acausal
from acausal.cli import main
from acausal.diagnose.calibrate import resolve_ranges
from acausal.errors import InputDataError, Location
from acausal.procedures.force_velocity import run_sine
from acausal.procedures.nvh import check_record
from bench.diagnosis_bench import BASELINE, MEASUREMENT

TWO_MASSES = str(EXAMPLES / "two_masses.yaml")
TRUTH = {"damper.d": 1500.0, "friction.coulomb": 80.0}


def run(capsys, *argv) -> tuple[int, str]:
    """``acausal ARGV`` in this process: the exit status and stderr."""
    code = main([str(item) for item in argv])
    return code, capsys.readouterr().err


def assert_one_line(err: str, *words: str) -> None:
    assert err.startswith("error: ") and err.count("\n") == 1, err
    for word in words:
        assert word in err, err


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """``(folder, compiled model)`` of the calibration tests' tiny damper."""
    folder = tmp_path_factory.mktemp("tiny")
    (folder / "tiny_damper.yaml").write_text(TINY_DAMPER)
    return folder, acausal.load(folder / "tiny_damper.yaml").compile()


@pytest.mark.parametrize(
    "arguments, option",
    [
        (["--stop-time", "0"], "--stop-time"),
        (["--stop-time", "-1"], "--stop-time"),
        (["--stop-time", "inf"], "--stop-time"),
        (["--stop-time", "nan"], "--stop-time"),
        (["--stop-time", "0.1", "--sample-rate", "0"], "--sample-rate"),
        (["--stop-time", "0.1", "--sample-rate", "-5"], "--sample-rate"),
        (["--stop-time", "0.1", "--sample-rate", "nan"], "--sample-rate"),
        (["--stop-time", "0.1", "--rtol", "nan"], "--rtol"),
        (["--stop-time", "0.1", "--rtol", "0"], "--rtol"),
        (["--stop-time", "0.1", "--rtol", "2"], "--rtol"),
        (["--procedure", "nvh", "--duration", "0"], "--duration"),
        (["--procedure", "fv", "--velocities", "0.1", "0"], "--velocities"),
        (["--procedure", "fv", "--tolerance-band", "inf"], "--tolerance-band"),
    ],
)
def test_meaningless_option_values_are_usage_errors(capsys, tmp_path, arguments, option):
    code, err = run(capsys, "simulate", TWO_MASSES, "--out", tmp_path, *arguments)
    assert code == 2
    assert_one_line(err, f"argument {option}:")


@pytest.mark.parametrize(
    "arguments, option",
    [
        (["calibrate", "set", "--max-evaluations", "0"], "--max-evaluations"),
        (["diagnose", "set", "--acceptance-threshold", "nan"], "--acceptance-threshold"),
        (["diagnose", "set", "--acceptance-threshold", "-1"], "--acceptance-threshold"),
        (["diagnose", "set", "--workers", "0"], "--workers"),
    ],
)
def test_meaningless_measured_data_options_are_usage_errors(capsys, arguments, option):
    code, err = run(capsys, *arguments)
    assert code == 2
    assert_one_line(err, f"argument {option}:")


@pytest.mark.parametrize(
    "arguments, words",
    [
        (["--stop-time", "1e6"], ("limit of 3600 s", "--stop-time")),
        (["--stop-time", "100", "--sample-rate", "1e12"], ("limit of 2e+07", "--sample-rate")),
        (["--procedure", "nvh", "--duration", "0.5"], ("shorter than", "--duration")),
        (["--procedure", "nvh", "--duration", "1e9"], ("limit of 2e+07", "--duration")),
        (["--stop-time", "0.1", "--set", "m1.m=nan"], ("--set m1.m",)),
        (["--stop-time", "0.1", "--set", "m1.m=true"], ("--set m1.m",)),
    ],
)
def test_too_large_runs_and_records_are_refused_before_allocating(
    capsys, tmp_path, arguments, words
):
    code, err = run(capsys, "simulate", TWO_MASSES, "--out", tmp_path, *arguments)
    assert code == 1
    assert_one_line(err, *words)


def test_a_true_false_value_in_a_set_file_is_refused(capsys, tmp_path):
    (tmp_path / "set.yaml").write_text("m1.m: true\n")
    command = ["simulate", TWO_MASSES, "--stop-time", "0.1", "--set-file", tmp_path / "set.yaml"]
    code, err = run(capsys, *command, "--out", tmp_path / "out")
    assert code == 1
    assert_one_line(err, "set.yaml:1:", "'m1.m' must be a number")


@pytest.mark.parametrize(
    "options, words",
    [
        ({"sample_rate": 0.0}, "sample rate must be above zero"),
        ({"sample_rate": True}, "sample rate must be a number"),
        ({"sample_rate": math.nan}, "sample rate must be a finite number"),
        ({"rtol": math.inf}, "rtol must be a finite number"),
        ({"stop_time": math.inf}, "stop time must be a finite number"),
        ({"stop_time": 1e6}, "limit of 3600 s"),
        ({"stop_time": 100.0, "sample_rate": 1e9}, "limit of 2e"),
    ],
)
def test_the_python_api_checks_what_the_command_line_forwards(options, words):
    model = acausal.load(TWO_MASSES).compile()
    with pytest.raises(InputDataError, match=words):
        model.simulate(**{"stop_time": 0.1, **options})


def test_an_nvh_record_is_checked_before_it_is_built():
    for duration in (0.0, -1.0, math.nan, 1.0):
        with pytest.raises(InputDataError, match="shorter than"):
            check_record(duration)
    with pytest.raises(InputDataError, match="--duration"):
        check_record(math.inf)
    check_record(26.0)


def test_a_calibration_range_outside_the_validity_bounds_is_refused(tiny):
    _, model = tiny
    with pytest.raises(InputDataError) as raised:
        resolve_ranges(model, ["friction.coulomb=-5:300"], Location())
    message = str(raised.value)
    assert "validity bounds of 'friction.coulomb' [0, inf]" in message
    assert "use friction.coulomb=0:300" in message
    for item in ("friction.coulomb=nan:300", "friction.coulomb=0:inf"):
        with pytest.raises(InputDataError, match="finite MIN < MAX"):
            resolve_ranges(model, [item], Location())
    assert resolve_ranges(model, ["friction.coulomb=0:300"], Location()) == {
        "friction.coulomb": (0.0, 300.0)
    }


def scaled_forces(folder, factor: float) -> None:
    """Rewrite the set's fv.csv with every force times ``factor`` (a unit slip)."""
    lines = (folder / "fv.csv").read_text().splitlines()
    rows = [lines[0]] + [
        ",".join([v, d, repr(factor * float(f))]) for v, d, f in (r.split(",") for r in lines[1:])
    ]
    (folder / "fv.csv").write_text("\n".join(rows) + "\n")


def test_a_measurement_set_in_kilonewtons_is_refused_before_fitting(capsys, tmp_path, tiny):
    folder = measured_set(tmp_path / "set", tiny, "  - {file: fv.csv, procedure: fv_points}\n")
    scaled_forces(folder, 1e-3)
    code, err = run(capsys, "calibrate", folder, "--out", tmp_path / "calibrated.yaml")
    assert code == 1
    assert_one_line(err, "fv.csv", "peak forces are", "times smaller", "kN")
    assert not (tmp_path / "calibrated.yaml").exists()


def test_a_record_in_millimetres_is_refused_before_fitting(capsys, tmp_path, tiny):
    _, model = tiny
    velocity, amplitude = 0.05, 0.0005  # a small stroke: in mm still below 1 (m)
    frequency = velocity / (2 * math.pi * amplitude)
    result, _ = run_sine(model, amplitude, frequency, 3, 400, parameters=TRUTH)
    test = f"  - {{file: record.csv, procedure: fv, peak_velocity: {velocity}, amplitude: {amplitude}}}\n"
    folder = measured_set(tmp_path / "set", tiny, test)
    lines = record_lines(
        "time,displacement,force", result.time, 1000.0 * result["stroke"], result["force"]
    )
    (folder / "record.csv").write_text("\n".join(lines) + "\n")
    code, err = run(capsys, "calibrate", folder, "--out", tmp_path / "calibrated.yaml")
    assert code == 1
    assert_one_line(err, "record.csv", "stroke amplitude", "times larger", "mm")


def bench_set(folder, factor: float = 1.0):
    """The fast-tier diagnosis bench's measurement set, its forces times ``factor``."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "baseline.yaml").write_text(BASELINE)
    (folder / "measurement.yaml").write_text(MEASUREMENT)
    lines = ["velocity,direction,force"] + [
        f"{v},{d},{factor * 1000.0 * v}"
        for v in (0.1, 0.3, 0.6)
        for d in ("rebound", "compression")
    ]
    (folder / "fv.csv").write_text("\n".join(lines) + "\n")
    return folder


def test_diagnose_refuses_a_set_in_kilonewtons_before_the_baseline_fit(
    capsys, tmp_path, monkeypatch
):
    import acausal.diagnose.diagnosis as diagnosis

    monkeypatch.setattr(diagnosis, "score", no_fit)
    code, err = run(capsys, "diagnose", bench_set(tmp_path / "set", 1e-3), "--out", tmp_path / "o")
    assert code == 1
    assert_one_line(err, "fv.csv", "peak forces are", "kN")


def no_fit(*arguments, **options):
    raise AssertionError("a fit started")


def test_a_misspelt_effect_is_refused_before_any_fit(capsys, tmp_path, monkeypatch):
    import acausal.diagnose.diagnosis as diagnosis

    monkeypatch.setattr(diagnosis, "score", no_fit)
    monkeypatch.setattr(diagnosis, "load", no_fit)
    folder = bench_set(tmp_path / "set")
    code, err = run(capsys, "diagnose", folder, "--effects", "frictionn", "--out", tmp_path / "o")
    assert code == 1
    assert_one_line(err, "no effect 'frictionn'", "did you mean 'friction'")


@pytest.mark.parametrize(
    "command",
    [
        ["simulate", TWO_MASSES, "--stop-time", "0.1", "--out", "{out}"],
        ["simulate", TWO_MASSES, "--procedure", "fv", "--out", "{out}"],
        ["calibrate", "set", "--out", "{out}/calibrated.yaml"],
        ["diagnose", "set", "--out", "{out}"],
    ],
)
def test_an_output_folder_that_cannot_be_written_is_refused_before_compute(
    capsys, tmp_path, monkeypatch, command
):
    calibrate = importlib.import_module("acausal.cli.calibrate")
    import acausal.diagnose.diagnosis as diagnosis

    for module, name in ((acausal, "load"), (calibrate, "calibrate"), (diagnosis, "diagnose")):
        monkeypatch.setattr(module, name, no_fit)
    (tmp_path / "file.txt").write_text("a file, so nothing can be made under it\n")
    out = str(tmp_path / "file.txt" / "out")
    code, err = run(capsys, *[item.replace("{out}", out) for item in command])
    assert code == 1
    assert_one_line(err, "cannot write the output folder named by --out")


def test_a_late_write_failure_keeps_the_result_and_says_where(capsys, tmp_path, monkeypatch):
    from acausal.simulate.model import SimulationResult

    original = SimulationResult.to_csv
    out = tmp_path / "out"

    def failing_in_out(self, path):
        if path.parent == out:
            raise OSError(28, "No space left on device")
        original(self, path)

    monkeypatch.setattr(SimulationResult, "to_csv", failing_in_out)
    code = main(["simulate", TWO_MASSES, "--stop-time", "0.1", "--out", str(out), "--json"])
    captured = capsys.readouterr()
    assert code == 0
    kept = Path(json.loads(captured.out)["results"])
    assert f"cannot write to {out} (No space left on device)" in captured.err
    assert f"the results are in {kept.parent}" in captured.err
    assert kept.parent != out and kept.read_text().startswith("time,")


def test_a_calibration_fit_is_never_lost_to_a_late_write_failure(capsys, tmp_path, monkeypatch):
    import acausal.cli.calibrate as cache  # the command's names, where it looks them up

    calibrate = importlib.import_module("acausal.cli.calibrate")

    original = cache.write_atomically
    out = tmp_path / "out" / "calibrated.yaml"

    def failing_in_out(path, text):
        if path == out:
            raise OSError(28, "No space left on device")
        original(path, text)

    monkeypatch.setattr(cache, "write_atomically", failing_in_out)
    monkeypatch.setattr(calibrate, "calibrate", lambda *arguments: {"parameters": {"d": 1.5}})
    code = main(["calibrate", "set", "--out", str(out), "--json"])
    captured = capsys.readouterr()
    assert code == 0
    kept = Path(json.loads(captured.out)["written"])
    assert f"the results are in {kept.parent}" in captured.err
    assert kept.name == "calibrated.yaml" and "d: 1.5" in kept.read_text()
