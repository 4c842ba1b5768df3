"""Calibration against a measurement set (acausal.diagnose.calibrate, ``acausal calibrate``).

The known-answer tests use a tiny damper: a position source strokes a viscous
damper (d) in parallel with Coulomb friction (F_c), so every peak force is
d·v + F_c and both parameters are identifiable from the velocity dependence.
"""

from __future__ import annotations

import importlib
import json
import math
from pathlib import Path

import numpy as np
import pytest

import acausal
from acausal.cli import main
from acausal.diagnose import CalibrationError, calibrate, load_measurement_set
from acausal.diagnose.calibrate import observations_of
from acausal.errors import InputDataError, IntegratorError, SchemaError, UnknownNameError
from acausal.model.yaml_source import load_yaml
from acausal.procedures import run_procedure, signals
from acausal.procedures.force_velocity import run_sine, write_force_velocity_csv

REPOSITORY = Path(__file__).resolve().parent.parent
TRUTH = {"damper.d": 1500.0, "friction.coulomb": 80.0}
VELOCITIES = (0.1, 0.3, 0.6, 1.0)

TINY_DAMPER = """\
description: Tiny damper for the calibration tests, viscous damping and Coulomb friction on a position source
components:
  frame: {type: fixed}
  actuator: {type: position_source}
  damper: {type: damper, parameters: {d: 1000.0}}
  friction: {type: friction, parameters: {viscous: 0.0, coulomb: 20.0, static: 20.0}}
  accelerometer: {type: acceleration_sensor}
connections:
  - [frame.flange, damper.flange_a, friction.flange_a]
  - [actuator.flange, damper.flange_b, friction.flange_b, accelerometer.flange]
inputs:
  displacement_command: {to: actuator.position, default: 0.0, unit: m}
outputs:
  force: actuator.flange.f
  stroke: actuator.flange.s
  rod_acceleration: accelerometer.acceleration.u
calibration:
  damper.d: {min: 200.0, max: 5000.0}
  friction.coulomb: {min: 0.0, max: 300.0}
"""


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """``(folder, compiled model)`` of the tiny damper."""
    folder = tmp_path_factory.mktemp("tiny")
    (folder / "tiny_damper.yaml").write_text(TINY_DAMPER)
    return folder, acausal.load(folder / "tiny_damper.yaml").compile()


def measured_set(folder: Path, tiny, tests: str, extra: str = "") -> Path:
    """A measurement set of the tiny damper whose fv points were simulated at TRUTH."""
    assembly, model = tiny[0] / "tiny_damper.yaml", tiny[1]
    folder.mkdir(parents=True, exist_ok=True)
    table = run_procedure(model, "fv", parameters=TRUTH, velocities=VELOCITIES)
    write_force_velocity_csv(table, folder / "fv.csv")
    write_force_velocity_csv(table, folder / "repeat.csv")
    (folder / "measurement.yaml").write_text(f"assembly: {assembly}\n{extra}tests:\n{tests}")
    return folder


def record_lines(header: str, *columns) -> list[str]:
    """CSV lines of a simulated record: the header, then one row per sample (exact repr)."""
    return [header] + [",".join(repr(float(v)) for v in row) for row in zip(*columns, strict=True)]


POINTS_AND_VALIDATION = (
    "  - {file: fv.csv, procedure: fv_points}\n"
    "  - {file: repeat.csv, procedure: fv_points, use: validation}\n"
)


def test_the_compiled_model_carries_the_calibration_block(tiny):
    _, model = tiny
    assert model.metadata["calibration"] == {
        "damper.d": {"min": 200.0, "max": 5000.0},
        "friction.coulomb": {"min": 0.0, "max": 300.0},
    }


def test_calibration_recovers_known_parameters(tiny, tmp_path):
    _, model = tiny
    start = model.default_parameters()
    for name, value in TRUTH.items():  # the fit cannot succeed by staying where it starts
        assert abs(start[name] - value) > 0.3 * value
    report = calibrate(measured_set(tmp_path, tiny, POINTS_AND_VALIDATION), model=model)
    assert report["parameters"]["damper.d"] == pytest.approx(1500.0, rel=2e-3)
    assert report["parameters"]["friction.coulomb"] == pytest.approx(80.0, rel=1e-2)
    assert report["start"] == {"damper.d": 1000.0, "friction.coulomb": 20.0}
    assert report["at_bound"] == []
    for direction in ("rebound", "compression"):
        assert report["velocity"][direction] == list(VELOCITIES)
        assert min(report["fit_percent"][direction]) > 99.9
    alternate = report["out_of_sample"]["alternate_points"]
    assert alternate["velocity"]["rebound"] == [0.3, 1.0]  # fitted on 0.1 and 0.6
    assert alternate["parameters"]["damper.d"] == pytest.approx(1500.0, rel=5e-3)
    assert min(alternate["mean_fit_percent"].values()) > 99.8
    validation = report["out_of_sample"]["validation"]["repeat.csv"]
    assert min(validation["mean_fit_percent"].values()) > 99.9


def test_fit_percent_is_the_papers_metric(tiny, tmp_path):
    """A unit whose forces are all 5 % above the model's true ones: fit 95 % everywhere."""
    _, model = tiny
    folder = measured_set(tmp_path, tiny, "  - {file: fv.csv, procedure: fv_points}\n")
    text = (folder / "fv.csv").read_text().splitlines()
    rows = [text[0]] + [
        ",".join([v, d, repr(1.05 * float(f))]) for v, d, f in (r.split(",") for r in text[1:])
    ]
    (folder / "fv.csv").write_text("\n".join(rows) + "\n")
    report = calibrate(folder, parameters=["damper.d"], model=model)  # F_c stays 20 N
    # One parameter cannot scale d·v + F_c by 5 % at every v, so the fit is not perfect,
    # and each fit is 100·(1 − |measured − predicted| / predicted) of the table it reports.
    for direction in ("rebound", "compression"):
        for measured, predicted, fit in zip(
            report["measured"][direction],
            report["predicted"][direction],
            report["fit_percent"][direction],
            strict=True,
        ):
            assert fit == pytest.approx(100 * (1 - abs(measured - predicted) / predicted))
    assert list(report["parameters"]) == ["damper.d"]


def test_measured_sine_record_is_read_like_the_fv_procedure(tiny, tmp_path):
    _, model = tiny
    velocity, amplitude = 0.3, 0.025
    frequency = velocity / (2 * math.pi * amplitude)
    result, _ = run_sine(model, amplitude, frequency, 3, 1000, parameters=TRUTH)
    lines = ["# simulated at the true parameters"] + record_lines(
        "time,displacement,force", result.time, result["stroke"], result["force"]
    )
    folder = measured_set(
        tmp_path, tiny, "  - {file: record.csv, procedure: fv, peak_velocity: 0.3}\n"
    )
    (folder / "record.csv").write_text("\n".join(lines) + "\n")
    points = observations_of(load_measurement_set(folder)).points
    expected = run_procedure(model, "fv", parameters=TRUTH, velocities=(velocity,))
    for point in points:
        measured = point.measured_force(0.0)  # no gas force in the tiny damper
        assert measured == pytest.approx(expected[point.direction][0], rel=1e-6)
        assert measured == pytest.approx(1500.0 * velocity + 80.0, rel=2e-3)
    # Fitting d alone, with F_c left at its 20 N, puts the whole 530 N peak on d·v.
    report = calibrate(folder, parameters=["damper.d"], model=model)
    assert report["parameters"]["damper.d"] == pytest.approx((530.0 - 20.0) / velocity, rel=3e-3)


def test_measured_nvh_record_matches_the_model_spectrum_at_the_truth(tiny, tmp_path):
    _, model = tiny
    duration = 4.0
    times, command = signals.band_limited_noise(duration)
    result = model.simulate(
        float(times[-1]),
        parameters=TRUTH,
        inputs={"displacement_command": (times, command)},
        sample_rate=5120.0,
    )
    lines = record_lines(
        "time,displacement,force,acceleration",
        result.time,
        result["stroke"],
        result["force"],
        result["rod_acceleration"],
    )
    folder = measured_set(
        tmp_path,
        tiny,
        "  - {file: fv.csv, procedure: fv_points}\n"
        f"  - {{file: nvh.csv, procedure: nvh, duration: {duration}}}\n",
    )
    (folder / "nvh.csv").write_text("\n".join(lines) + "\n")
    report = calibrate(folder, model=model)
    spectrum = report["spectra"]["nvh.csv"]
    assert spectrum["frequency"][0] == 70 and len(spectrum["residual_dB"]) == 34
    assert spectrum["rms_dB"] < 0.01  # the same Welch read-out on both sides
    assert report["parameters"]["damper.d"] == pytest.approx(1500.0, rel=2e-3)


def test_cli_json_and_the_set_file(tiny, tmp_path, capsys):
    _, model = tiny
    folder = measured_set(tmp_path / "set", tiny, POINTS_AND_VALIDATION)
    out = tmp_path / "calibrated.yaml"
    assert main(["calibrate", str(folder), "--out", str(out), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report) >= {"parameters", "fit_percent", "mean_fit_percent", "out_of_sample"}
    assert set(report["fit_percent"]) == {"rebound", "compression"}
    assert set(report["out_of_sample"]) == {"alternate_points", "validation"}
    written = load_yaml(out).data
    assert written == report["parameters"]  # a --set-file: {path: SI value}
    assert main(["calibrate", str(folder), "--out", str(out), "--parameters", "damper.d"]) == 0
    table = capsys.readouterr().out
    assert "damper.d" in table and "friction.coulomb" not in table and "mean fit" in table


def test_cli_errors_are_one_line_and_write_nothing(tiny, tmp_path, capsys):
    _, model = tiny
    folder = measured_set(tmp_path / "set", tiny, POINTS_AND_VALIDATION)
    out = tmp_path / "calibrated.yaml"
    for parameters, words in (
        ("damper.dd", "did you mean 'damper.d'"),
        ("frame.s0", "has no calibration range"),
        ("damper.d=5:1", "MIN < MAX"),
    ):
        status = main(["calibrate", str(folder), "--out", str(out), "--parameters", parameters])
        message = capsys.readouterr().err
        assert status == 1 and words in message and message.count("\n") == 1
    assert not out.exists()


def test_a_failing_model_run_is_a_located_calibration_error(tiny, tmp_path, monkeypatch):
    _, model = tiny
    folder = measured_set(tmp_path, tiny, POINTS_AND_VALIDATION)
    module = importlib.import_module("acausal.diagnose.calibrate")  # the function shadows it
    real = module.evaluate
    calls = []

    def failing(model, parameters, observations):
        calls.append(parameters)
        if len(calls) > 2:
            raise IntegratorError("integration failed at t = 0.1 s")
        return real(model, parameters, observations)

    monkeypatch.setattr(module, "evaluate", failing)
    out = tmp_path / "calibrated.yaml"
    with pytest.raises(CalibrationError, match=r"damper\.d = .*integration failed") as caught:
        calibrate(folder, model=model)
    assert caught.value.location.file == str(folder / "measurement.yaml")
    assert main(["calibrate", str(folder), "--out", str(out)]) == 1
    assert not out.exists()


def test_an_explicit_range_for_a_parameter_outside_the_block(tiny, tmp_path):
    _, model = tiny
    folder = measured_set(tmp_path, tiny, "  - {file: fv.csv, procedure: fv_points}\n")
    report = calibrate(folder, parameters=["damper.d=1000:2000", "friction.coulomb"], model=model)
    assert report["ranges"]["damper.d"] == {"min": 1000.0, "max": 2000.0}
    assert report["parameters"]["damper.d"] == pytest.approx(1500.0, rel=2e-3)


# -- the calibration block of an assembly ------------------------------------------------
@pytest.mark.parametrize(
    "block, error, words, line",
    [
        ("  damper.d: {min: 5000.0, max: 200.0}\n", SchemaError, "min 5000 must be below", 2),
        ("  damper.d: {min: 1.0}\n", SchemaError, "missing key 'max'", 2),
        ("  damper.d: {min: 1.0, max: 2.0, step: 1}\n", SchemaError, "unknown key 'step'", 2),
        ("  damper.d: {min: one, max: 2.0}\n", SchemaError, "must be a number", 2),
    ],
)
def test_malformed_calibration_blocks_fail_on_loading(tmp_path, block, error, words, line):
    head, _, _ = TINY_DAMPER.partition("calibration:\n")
    path = tmp_path / "tiny.yaml"
    path.write_text(head + "calibration:\n" + block)
    offset = head.count("\n")
    with pytest.raises(error, match=words) as caught:
        acausal.load(path)
    assert caught.value.location.line == offset + line


@pytest.mark.parametrize(
    "block, error, words",
    [
        ("  damper.damping: {min: 1.0, max: 2.0}\n", UnknownNameError, "no parameter"),
        ("  damper.d: {min: -1.0, max: 2.0}\n", SchemaError, "validity bounds"),
    ],
)
def test_calibration_paths_and_bounds_are_checked_when_compiling(tmp_path, block, error, words):
    head, _, _ = TINY_DAMPER.partition("calibration:\n")
    path = tmp_path / "tiny.yaml"
    path.write_text(head + "calibration:\n" + block)
    assembly = acausal.load(path)
    assert list(assembly.calibration) == [block.split(":")[0].strip()]
    with pytest.raises(error, match=words) as caught:
        assembly.compile()
    assert caught.value.location.file == str(path)
    assert caught.value.location.line == head.count("\n") + 2


def test_monotube_on_rig_declares_at_most_five_calibration_parameters():
    assembly = acausal.load(REPOSITORY / "assemblies" / "monotube_on_rig.yaml")
    assert 1 <= len(assembly.calibration) <= 5
    for limits in assembly.calibration.values():
        assert limits.minimum < limits.maximum


@pytest.mark.slow
def test_paper_case2_calibrates_end_to_end(tmp_path):
    report = calibrate(REPOSITORY / "assemblies" / "measurements" / "paper_case2")
    assert set(report["parameters"]) == set(
        acausal.load(REPOSITORY / "assemblies" / "monotube_on_rig.yaml").calibration
    )
    for table in (report, report["out_of_sample"]["alternate_points"]):
        assert all(np.isfinite(v) for v in table["fit_percent"]["rebound"])
    validation = report["out_of_sample"]["validation"]["case_42_rebound.csv"]
    assert len(validation["fit_percent"]["rebound"]) == 6
    assert validation["fit_percent"]["compression"] == []
    # The targets that the model meets (paper's in-sample rebound mean 97.4 %;
    # 96 % out of sample), and the compression levels it reached (targets 96.6 / 96 %,
    # not met: the note and assemblies/README.md say why).
    alternate = report["out_of_sample"]["alternate_points"]["mean_fit_percent"]
    assert report["mean_fit_percent"]["rebound"] >= 97.4
    assert alternate["rebound"] >= 96.0
    assert validation["mean_fit_percent"]["rebound"] >= 96.0
    assert report["mean_fit_percent"]["compression"] >= 95.0
    assert alternate["compression"] >= 90.0


def test_an_unknown_parameter_of_the_set_is_located(tiny, tmp_path):
    _, model = tiny
    folder = measured_set(
        tmp_path,
        tiny,
        "  - {file: fv.csv, procedure: fv_points}\n",
        extra="parameters:\n  damper.dd: 1500.0\n",
    )
    with pytest.raises(UnknownNameError, match="did you mean 'damper.d'") as caught:
        calibrate(folder, model=model)
    assert caught.value.location.file == str(folder / "measurement.yaml")
    assert caught.value.location.line == 3


def test_a_record_too_short_for_its_read_out_is_located(tiny, tmp_path):
    _, model = tiny
    folder = measured_set(
        tmp_path,
        tiny,
        "  - {file: fv.csv, procedure: fv_points}\n"
        "  - {file: nvh.csv, procedure: nvh}\n"
        "  - {file: fv_short.csv, procedure: fv, peak_velocity: 0.3}\n",
    )
    times = np.arange(0.0, 0.5, 1 / 5120)
    zeros = np.zeros_like(times)
    for name in ("nvh.csv", "fv_short.csv"):
        header = "time,displacement,force,acceleration"
        (folder / name).write_text("\n".join(record_lines(header, times, zeros, zeros, zeros)))
    with pytest.raises(InputDataError, match="nvh.csv: the record lasts 0.4998") as caught:
        calibrate(folder, model=model)
    assert caught.value.location.line == 4  # the test's entry in measurement.yaml
    (folder / "measurement.yaml").write_text(
        (folder / "measurement.yaml")
        .read_text()
        .replace("  - {file: nvh.csv, procedure: nvh}\n", "")
    )
    with pytest.raises(
        InputDataError, match="fv_short.csv: the record lasts .* less than one cycle"
    ):
        calibrate(folder, model=model)
