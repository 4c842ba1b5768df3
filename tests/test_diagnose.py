"""The sim-to-real diagnosis (acausal.diagnose.diagnosis, ``acausal diagnose``).

The measured data come from a *truth* assembly, a viscous damper with seal
friction in parallel, whose damping is 3 % above the baseline's nominal
(within its declared 5 % tolerance), with 1 % noise. The baseline the
diagnosis sees is the same damper without friction. With friction in the
truth the diagnosis must credit friction, recover its force and close the gap;
without it, it must accept nothing. The localisation is checked on hand-made
cells.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

import acausal
from acausal.cli import main
from acausal.diagnose import load_measurement_set
from acausal.diagnose.diagnosis import closed_share, diagnose
from acausal.diagnose.localise import Cell, fixed_regions, flagged, gap, localise
from acausal.errors import AcausalError
from acausal.procedures import run_procedure
from acausal.procedures.force_velocity import write_force_velocity_csv
from bench.diagnosis_bench import BASELINE, DAMPER, MEASUREMENT, VELOCITIES

# The viscous damper, its measurement set and velocities are the fast-tier bench's.
TRUTH = DAMPER.format(
    description="the truth, the damper with seal friction",
    extra="  seal: {type: friction, parameters: {viscous: 0.0, coulomb: 0.0, static: 0.0}}\n",
    a=", seal.flange_a",
    b=", seal.flange_b",
)


@pytest.fixture(scope="module")
def truth(tmp_path_factory):
    folder = tmp_path_factory.mktemp("truth")
    (folder / "truth.yaml").write_text(TRUTH)
    return acausal.load(folder / "truth.yaml").compile()


def measured(folder, truth, coulomb: float, seed: int = 0, damping: float = 1030.0):
    """A measurement set of the truth at ``coulomb`` [N], ``damping`` (+3 %), 1 % noise."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "baseline.yaml").write_text(BASELINE)
    (folder / "measurement.yaml").write_text(MEASUREMENT)
    parameters = {"damper.d": damping, "seal.coulomb": coulomb, "seal.static": coulomb}
    table = run_procedure(truth, "fv", parameters=parameters, velocities=VELOCITIES)
    noise = np.random.default_rng(seed)
    for direction in ("rebound", "compression"):
        table[direction] = [f * (1.0 + 0.01 * noise.normal()) for f in table[direction]]
    write_force_velocity_csv(table, folder / "fv.csv")
    return folder


def test_friction_in_the_data_is_found_recovered_and_closes_the_gap(tmp_path, truth):
    report = diagnose(load_measurement_set(measured(tmp_path, truth, coulomb=40.0)))
    assert report["verdict"] == {"status": "explained", "accepted": ["friction"], "out_of_spec": []}
    # This assembly has no top mount: that effect is set aside, and said so.
    assert "mount_hysteresis" in report["not_applicable"]
    friction = next(e for e in report["effects"] if e["name"] == "friction" and e["accepted"])
    assert friction["parameters"]["friction.coulomb"] == pytest.approx(40.0, rel=0.1)
    low, high = friction["intervals_90"]["friction.coulomb"]
    assert low < friction["parameters"]["friction.coulomb"] < high and high - low < 20.0
    # Screening saw it first: friction's fingerprint removes most of the calibrated residual.
    (scores,) = [s["candidates"] for s in report["screening"] if s["step"] == 1]
    assert scores[0]["name"] == "friction" and scores[0]["score"] > 0.5
    # Friction is linear in F_c: the linearised start is near the truth.
    assert 25.0 < scores[0]["start"]["friction.coulomb"] < 60.0
    # The low-speed cells it fixed are named.
    assert any("m/s" in region["where"] for region in friction["fixed_regions"])
    assert report["gap_before"] > 5.0 and report["gap_after"] < 1.5
    assert report["shrink"] == pytest.approx(report["gap_before"] / report["gap_after"])
    assert report["closed_share"] > 0.95
    # With friction credited, the damping tolerance is back in spec.
    assert report["final"]["tolerance_out_of_spec"] == []
    assert abs(report["final"]["nuisance_percent"]["damper.d"]) < 5.0
    # Friction is a constant force: the largest relative residuals are at low speed.
    low = [c for c in report["cells"] if c["coordinate"] <= 0.1]
    high = [c for c in report["cells"] if c["coordinate"] >= 0.8]
    assert min(abs(c["z_calibrated"]) for c in low) > max(abs(c["z_calibrated"]) for c in high)


def test_a_frozen_threshold_above_the_gain_credits_nothing_and_is_reported(tmp_path, truth):
    """τ is the diagnosis's argument: the same data, with τ above friction's evidence."""
    measurement = load_measurement_set(measured(tmp_path, truth, coulomb=40.0))
    default = diagnose(measurement, ["friction"])
    (friction,) = [e for e in default["effects"] if e["accepted"]]
    assert default["acceptance_threshold"] == {"evidence": 2.0, "provisional": True}
    # The evidence is the held-out ΔL over the dispersion of friction's held-out cells.
    assert friction["evidence"] == pytest.approx(
        friction["delta_nll"] / max(1.0, friction["heldout_gap"] ** 2)
    )
    frozen = diagnose(measurement, ["friction"], acceptance_threshold=friction["evidence"] + 1)
    # Without friction the damping tolerance takes what it can, and hits its bound.
    assert frozen["verdict"] == {
        "status": "tolerance_out_of_spec",
        "accepted": [],
        "out_of_spec": ["damper.d", "gain:force"],
    }
    assert frozen["acceptance_threshold"] == {
        "evidence": friction["evidence"] + 1,
        "provisional": False,
    }
    assert frozen["effects"][0]["delta_nll"] == pytest.approx(friction["delta_nll"])


def test_without_friction_in_the_data_nothing_is_credited(tmp_path, truth):
    report = diagnose(load_measurement_set(measured(tmp_path, truth, coulomb=0.0)))
    assert report["verdict"] == {"status": "no_effect_needed", "accepted": [], "out_of_spec": []}
    assert report["gap_before"] < 1.5 < report["gap_nominal"]  # the tolerance explains the gap
    assert not report["effects"][0]["accepted"]
    assert report["gap_after"] == report["gap_before"]


def test_a_tolerance_beyond_spec_is_released_and_named_not_credited_as_physics(tmp_path, truth):
    """Damping 15 % above nominal, three tolerances: held at its prior the tolerance sits
    at its bound; released, it is fitted beyond its band and named, and no effect is."""
    folder = measured(tmp_path, truth, coulomb=0.0, damping=1150.0)
    report = diagnose(load_measurement_set(folder))
    assert report["verdict"] == {
        "status": "tolerance_out_of_spec",
        "accepted": [],
        "out_of_spec": ["damper.d"],
    }
    assert "damper.d" in report["baseline"]["tolerance_out_of_spec"]
    (released,) = [e for e in report["effects"] if e["accepted"]]
    assert released["kind"] == "tolerance" and released["name"] == "tolerance:damper.d"
    assert released["spec"] == pytest.approx([950.0, 1050.0])
    low, high = released["intervals_90"]["damper.d"]
    assert 1050.0 < low < released["parameters"]["damper.d"] < high < 1200.0
    assert report["final"]["released_percent"]["damper.d"] == pytest.approx(15.0, abs=2.0)
    assert report["gap_before"] > 3.0 and report["gap_after"] < 1.5
    # Friction was screened again against the released tolerance, and not credited.
    assert [screening["step"] for screening in report["screening"]] == [1, 2]
    assert not any(e["accepted"] for e in report["effects"] if e["kind"] == "effect")


def test_the_calibration_set_is_reported_against_the_design_values():
    """Against the unit's value where it has one, else the assembly's; effects and zero
    design values have no shift."""
    from acausal.diagnose import diagnosis

    hypothesis = diagnosis.Hypothesis(
        None,
        {"valve.preload": 7e-5, "valve.gap": 0.0},
        {
            "valve.cd": (0.5, 0.9),
            "valve.preload": (0.0, 2e-4),
            "valve.gap": (0.0, 1e-4),
            "friction.coulomb": (0.0, 300.0),
        },
        {},
        nulls={"friction.coulomb": 0.0},
        defaults={"valve.cd": 0.8, "valve.preload": 5e-5, "valve.gap": 2e-5},
    )
    values = {"valve.cd": 0.72, "valve.preload": 1.05e-4, "valve.gap": 3e-5, "friction.coulomb": 40}
    fitted = diagnosis.FitResult(values, {}, [], 1, 0.0)
    scored = diagnosis.Scored(hypothesis, fitted, [], [], [])
    assert diagnosis._fitted(scored)["calibration_shift_percent"] == pytest.approx(
        {"valve.cd": -10.0, "valve.preload": 50.0}
    )


def test_a_real_fit_reports_its_calibration_set_against_the_assembly_and_at_a_range_end(
    tmp_path, truth
):
    """The damping calibrated instead of toleranced: its shift is against the assembly's
    1000 N·s/m (the unit gives none), and a range ending below the unit's is flagged."""
    folder = measured(tmp_path, truth, coulomb=0.0, damping=1100.0)
    (folder / "measurement.yaml").write_text(MEASUREMENT.replace("tolerances: {damper.d: 5}\n", ""))
    reports = {}
    for top in (1200.0, 1050.0):
        calibration = f"calibration:\n  damper.d: {{min: 800.0, max: {top}}}\n"
        (folder / "baseline.yaml").write_text(BASELINE + calibration)
        reports[top] = diagnose(load_measurement_set(folder), ["friction"])["baseline"]
    assert reports[1200.0]["calibration_shift_percent"]["damper.d"] == pytest.approx(10.0, abs=2.0)
    assert reports[1200.0]["calibration_at_bound"] == []
    assert reports[1050.0]["calibration_shift_percent"]["damper.d"] == pytest.approx(5.0, abs=0.1)
    assert reports[1050.0]["calibration_at_bound"] == ["damper.d"]


def test_a_better_fitting_candidate_that_fails_does_not_hide_one_that_passes(
    tmp_path, truth, monkeypatch
):
    """Each greedy step takes the passing candidate of largest evidence, not just the largest."""
    from acausal.diagnose import diagnosis

    folder = measured(tmp_path, truth, coulomb=40.0)
    # A second candidate of the same physics, made to fit better and fail (at a range end).
    (folder / "measurement.yaml").write_text(
        MEASUREMENT.replace(
            "effects: {",
            "effects: {mount_hysteresis: {between: [damper.flange_a, damper.flange_b]}, ",
        )
    )
    judge = diagnosis._judge

    def judged(before, after, threshold):
        judgement = judge(before, after, threshold)
        if any(effect.name == "mount_hysteresis" for effect, _ in after.hypothesis.effects):
            added = ["mount_hysteresis.coulomb"]
            return {**judgement, "evidence": judgement["evidence"] + 1e3,
                    "accepted": False, "at_bound": added}  # fmt: skip
        return judgement

    monkeypatch.setattr(diagnosis, "_judge", judged)
    report = diagnose(load_measurement_set(folder), ["friction", "mount_hysteresis"])
    assert report["verdict"]["accepted"] == ["friction"]
    first = [e for e in report["effects"] if e["step"] == 1 and e["fitted"]]
    assert max(first, key=lambda e: e["evidence"])["name"] == "mount_hysteresis"


def test_diagnose_command_writes_the_report_and_the_figure(tmp_path, truth, capsys):
    folder = measured(tmp_path / "set", truth, coulomb=40.0)
    out = tmp_path / "out"
    assert main(["diagnose", str(folder), "--out", str(out), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    for key in ("gap_before", "gap_after", "shrink", "localisation", "effects", "verdict"):
        assert key in report
    assert {"view", "where", "share"} <= set(report["localisation"][0])
    assert {"name", "heldout_gap", "shrink", "parameters", "accepted"} <= set(report["effects"][0])
    # The command fits the folds on two processes: the same conclusion as in one.
    assert report["verdict"] == {"status": "explained", "accepted": ["friction"], "out_of_spec": []}
    assert report["effects"][0]["parameters"]["friction.coulomb"] == pytest.approx(40.0, rel=0.1)
    assert (out / "diagnosis.json").exists() and (out / "residuals.png").stat().st_size > 0
    assert main(["diagnose", str(folder), "--effects", "fricton", "--out", str(out)]) == 1
    assert "no effect 'fricton'" in capsys.readouterr().err


def test_an_effect_whose_ports_are_not_in_the_assembly_is_a_located_error(tmp_path, truth):
    folder = measured(tmp_path, truth, coulomb=0.0)
    text = (folder / "measurement.yaml").read_text().replace("damper.flange_a", "damper.rod")
    (folder / "measurement.yaml").write_text(text)
    with pytest.raises(AcausalError, match="do not apply to .*baseline.yaml"):
        diagnose(load_measurement_set(folder))


def test_bad_tolerances_are_located(tmp_path, truth):
    folder = measured(tmp_path, truth, coulomb=0.0)
    text = (folder / "measurement.yaml").read_text()
    (folder / "measurement.yaml").write_text(text.replace("damper.d: 5", "damper.d: 150"))
    with pytest.raises(AcausalError, match="percentage from 0 to 100"):
        load_measurement_set(folder)
    (folder / "measurement.yaml").write_text(text.replace("damper.d: 5", "damper.e: 5"))
    with pytest.raises(AcausalError, match="tolerances: no parameter 'damper.e'"):
        diagnose(load_measurement_set(folder))


def cell(coordinate, z, direction="rebound", measured=100.0):
    """A force cell of σ = 1 N whose residual is ``z``."""
    return Cell("force_velocity", "t.csv", direction, coordinate, measured, measured - z, 1.0,
                0.02 * measured, f"t@{coordinate}")  # fmt: skip


def test_localisation_flags_what_is_significant_both_ways_and_shares_the_excess():
    cells = [cell(0.1, 0.5), cell(0.2, 6.0), cell(0.3, 5.0), cell(0.5, 0.2), cell(1.0, 4.0)]
    # Statistically significant but practically not: 4 σ is 4 N, below 2 % of 1000 N.
    cells.append(cell(1.0, 4.0, "compression", measured=1000.0))
    assert flagged(cells).tolist() == [False, True, True, False, True, False]
    regions = localise(cells)
    assert [(r.where, r.cells) for r in regions] == [
        ("rebound 0.2–0.3 m/s", 2),
        ("rebound 1 m/s", 1),
    ]
    excess = 35.0 + 24.0 + 15.0 + 15.0  # Σ max(z² − 1, 0)
    assert regions[0].share == pytest.approx(59.0 / excess)
    assert gap([cell(0.1, 3.0), cell(0.2, 4.0)]) == pytest.approx(np.sqrt(12.5))
    assert closed_share(3.0, 1.0) == 1.0 and closed_share(3.0, np.sqrt(5.0)) == pytest.approx(0.5)


def test_fixed_regions_are_those_flagged_before_and_not_after():
    before = [cell(0.1, 8.0), cell(0.2, 6.0), cell(0.3, 5.0), cell(1.0, 4.0)]
    after = [cell(0.1, 0.5), cell(0.2, 0.3), cell(0.3, 5.0), cell(1.0, 4.0)]
    assert [(r.where, r.cells) for r in fixed_regions(before, after)] == [
        ("rebound 0.1–0.2 m/s", 2)
    ]
    assert fixed_regions(before, before) == []


ROD_ON_MOUNT = """\
description: {description}
components:
  frame: {{type: fixed}}
  load_cell: {{type: force_sensor}}
  mount: {{type: spring, parameters: {{c: 1.0e6}}}}
  mount_damping: {{type: damper, parameters: {{d: 300.0}}}}
  rod: {{type: mass, parameters: {{m: 1.5}}}}
  damper: {{type: damper, parameters: {{d: 1000.0}}}}
{extra}  actuator: {{type: position_source}}
  accelerometer: {{type: acceleration_sensor}}
  stroke: {{type: position_sensor}}
connections:
  - [frame.flange, load_cell.flange_a]
  - [load_cell.flange_b, mount.flange_a, mount_damping.flange_a]
  - [mount.flange_b, mount_damping.flange_b, rod.flange, damper.flange_a{a}, accelerometer.flange]
  - [actuator.flange, damper.flange_b{b}, stroke.flange]
inputs:
  displacement_command: {{to: actuator.position, default: 0.0, unit: m}}
outputs:
  force: load_cell.force.u
  stroke: stroke.position.u
  rod_acceleration: accelerometer.acceleration.u
"""


def rod_on_mount_set(folder, coulomb: float):
    """A set of peak forces and a 2.5 s spectrum of the rod on its mount, seal friction ``coulomb``."""
    from acausal.procedures import signals
    from acausal.procedures.nvh import SAMPLE_RATE, SEED

    truth_text = ROD_ON_MOUNT.format(
        description="truth",
        extra=f"  seal: {{type: friction, parameters: {{viscous: 0.0, coulomb: {coulomb}, "
        f"static: {coulomb}}}}}\n",
        a=", seal.flange_a",
        b=", seal.flange_b",
    )
    (folder / "truth.yaml").write_text(truth_text)
    (folder / "baseline.yaml").write_text(
        ROD_ON_MOUNT.format(description="baseline", extra="", a="", b="")
    )
    truth = acausal.load(folder / "truth.yaml").compile()
    table = run_procedure(truth, "fv", velocities=(0.05, 0.1, 0.3, 0.8))
    noise = np.random.default_rng(1)
    for direction in ("rebound", "compression"):
        table[direction] = [f * (1.0 + 0.01 * noise.normal()) for f in table[direction]]
    write_force_velocity_csv(table, folder / "fv.csv")
    times, command = signals.band_limited_noise(2.5, SAMPLE_RATE, peak_to_peak=0.010, seed=SEED)
    record = signals.drive(truth, times, command, SAMPLE_RATE, None, 1e-6)
    rows = np.column_stack(
        [record.time, record["stroke"], record["force"], record["rod_acceleration"]]
    )
    np.savetxt(folder / "nvh.csv", rows, delimiter=",", comments="",
               header="time,displacement,force,acceleration")  # fmt: skip
    (folder / "measurement.yaml").write_text(
        "assembly: baseline.yaml\n"
        "tolerances: {damper.d: 5}\n"
        "gains: {force_percent: 2, displacement_percent: 0}\n"
        "repeatability: {force_percent: 1.0, psd_dB: 1.5}\n"
        "effects: {friction: {between: [damper.flange_a, damper.flange_b]}}\n"
        "tests:\n"
        "  - {file: fv.csv, procedure: fv_points}\n"
        "  - {file: nvh.csv, procedure: nvh, duration: 2.5}\n"
    )
    return folder


def test_cross_view_friction_fitted_on_one_view_predicts_the_other(tmp_path, monkeypatch):
    """Friction fitted on the peak forces predicts the spectrum, and the reverse; an effect
    that predicted a view worse than by all it gains held out would not be accepted."""
    from acausal.diagnose import diagnosis

    rod_on_mount_set(tmp_path, coulomb=20.0)
    report = diagnose(load_measurement_set(tmp_path), workers=2)
    assert report["verdict"]["accepted"] == ["friction"]
    views = report["cross_view"]
    assert set(views) == {"force_velocity", "psd"}
    for view in views.values():
        assert view["gap_after"] < 0.5 * view["gap_before"]
    (friction,) = [e for e in report["effects"] if e["accepted"]]
    assert friction["cross_view_worse"] == []
    assert min(friction["cross_view_delta_nll"].values()) > 0
    # Each view alone supports friction: its fit there gains more than τ.
    assert min(friction["cross_view_support_delta_nll"].values()) > 2.0
    # The same data, had friction fitted on the spectrum spoilt the peak forces by more
    # than all it gains held out; by less, it still explains.
    gains = diagnosis.CrossViews.gains
    gained = friction["delta_nll"]
    assert gained > 4.0  # half of it exceeds τ: a loss the rule of τ alone would reject
    for loss, accepted in ((1.5 * gained, []), (0.5 * gained, ["friction"])):
        monkeypatch.setattr(
            diagnosis.CrossViews,
            "gains",
            lambda self, before, after, loss=loss: {
                **gains(self, before, after),
                "force_velocity": -loss,
            },
        )
        report = diagnose(load_measurement_set(tmp_path), workers=2)  # gains: in this process
        assert report["verdict"]["accepted"] == accepted
        worse = [] if accepted else ["force_velocity"]
        assert report["effects"][0]["cross_view_worse"] == worse
    # Had the spectrum not supported friction, its fit there would test nothing.
    monkeypatch.setattr(
        diagnosis.CrossViews,
        "gains",
        lambda self, before, after: {"force_velocity": -10 * gained, "psd": 10.0},
    )
    monkeypatch.setattr(
        diagnosis.CrossViews,
        "support",
        lambda self, before, after: {"force_velocity": 0.5, "psd": 10.0},
    )
    report = diagnose(load_measurement_set(tmp_path), workers=2)
    assert report["verdict"]["accepted"] == ["friction"]


def test_a_column_that_moves_only_a_gain_reruns_no_spectrum(tmp_path, monkeypatch):
    """Gains change no model parameter: the force gain's column costs no model run, the
    displacement gain's only the sine runs, and both read the point's own spectrum."""
    from acausal.diagnose.calibrate import observations_of
    from acausal.diagnose.diagnosis import Hypothesis, cells_of
    from acausal.procedures import signals
    from acausal.procedures.nvh import SAMPLE_RATE

    measurement = load_measurement_set(rod_on_mount_set(tmp_path, coulomb=20.0))
    model = acausal.load(measurement.assembly).compile()
    tolerances = {"damper.d": 0.05, "gain:force": 0.02, "gain:displacement": 0.03}
    hypothesis = Hypothesis(model, {"damper.d": 1000.0}, {}, tolerances)
    observations = observations_of(measurement)
    runs = []
    drive = signals.drive

    def counted(model, times, command, sample_rate, *arguments):
        runs.append("nvh" if sample_rate == SAMPLE_RATE and times[-1] > 2.0 else "fv")
        return drive(model, times, command, sample_rate, *arguments)

    monkeypatch.setattr(signals, "drive", counted)

    def cells_and_runs(deviations):
        runs.clear()
        cells = cells_of(hypothesis, {}, deviations, observations)
        views = {cell.view for cell in cells}
        return {view: [c.predicted for c in cells if c.view == view] for view in views}, set(runs)

    point, point_runs = cells_and_runs({"damper.d": 0.01})
    assert point_runs == {"fv", "nvh"}
    force_gain, force_runs = cells_and_runs({"damper.d": 0.01, "gain:force": 0.01})
    assert force_runs == set()
    assert force_gain["psd"] == point["psd"]
    np.testing.assert_allclose(
        force_gain["force_velocity"], 1.01 * np.array(point["force_velocity"])
    )
    stroke_gain, stroke_runs = cells_and_runs({"damper.d": 0.01, "gain:displacement": 0.01})
    assert stroke_runs == {"fv"}
    assert stroke_gain["psd"] == point["psd"]
    assert stroke_gain["force_velocity"] != point["force_velocity"]


def test_a_hypothesis_whose_fit_fails_is_reported_without_losing_the_others(
    tmp_path, truth, monkeypatch
):
    """score_all maps a failed hypothesis to its error; the others are scored as alone."""
    from acausal.diagnose import diagnosis
    from acausal.diagnose.calibrate import CalibrationError, observations_of

    measurement = load_measurement_set(measured(tmp_path / "set", truth, coulomb=0.0))
    model = acausal.load(measurement.assembly).compile()
    observations = observations_of(measurement)
    unit = {"damper.d": 1000.0}
    working = diagnosis.Hypothesis(model, unit, {}, {"damper.d": 0.05})
    broken = diagnosis.Hypothesis(model, unit, {}, {"damper.d": 0.05, "gain:force": 0.02})
    fit = diagnosis.fit

    def failing(hypothesis, *arguments):
        if hypothesis is broken:
            raise CalibrationError("the model run failed at a trial point")
        return fit(hypothesis, *arguments)

    monkeypatch.setattr(diagnosis, "fit", failing)
    scored = diagnosis.score_all({"working": working, "broken": broken}, observations)
    assert isinstance(scored["broken"], CalibrationError)
    alone = diagnosis.score(working, observations)
    assert scored["working"].heldout_gap == pytest.approx(alone.heldout_gap)
    assert scored["working"].full.values == alone.full.values
    with pytest.raises(CalibrationError, match="trial point"):
        diagnosis.score(broken, observations)


def sine_records(folder, truth, coulomb: float, drift_per_cycle: float = 0.0, seed: int = 0):
    """Sine tests of the truth at 0.05, 0.2 and 0.8 m/s, 6 cycles each, as time-series fv tests.

    Each cycle's force carries its own gain, 1 % spread (the repeatability) and
    ``drift_per_cycle`` more per cycle; damping +3 %.
    """
    from acausal.procedures.force_velocity import run_sine

    folder.mkdir(parents=True, exist_ok=True)
    (folder / "baseline.yaml").write_text(BASELINE)
    noise = np.random.default_rng(seed)
    parameters = {"damper.d": 1030.0, "seal.coulomb": coulomb, "seal.static": coulomb}
    tests = []
    for velocity in (0.05, 0.2, 0.8):
        frequency = velocity / (2 * np.pi * 0.025)
        result, _ = run_sine(truth, 0.025, frequency, 6, 400, parameters)
        cycle_number = np.floor(result.time * frequency)
        gains = 1 + 0.01 * noise.normal(size=7) + drift_per_cycle * np.arange(7)
        force = result["force"] * gains[cycle_number.astype(int).clip(0, 6)]
        name = f"sine_{velocity:g}.csv"
        rows = np.column_stack([result.time, result["stroke"], force])
        np.savetxt(folder / name, rows, delimiter=",", header="time,displacement,force",
                   comments="")  # fmt: skip
        tests.append(f"  - {{file: {name}, procedure: fv, peak_velocity: {velocity}, "
                     f"amplitude: 0.025}}\n")  # fmt: skip
    (folder / "measurement.yaml").write_text(
        MEASUREMENT.split("tests:")[0] + "tests:\n" + "".join(tests)
    )
    return folder


def test_loops_place_friction_at_the_reversals_and_the_cycles_show_no_drift(tmp_path, truth):
    report = diagnose(load_measurement_set(sine_records(tmp_path, truth, coulomb=30.0)))
    loops = [c for c in report["cells"] if c["view"] == "loop"]
    assert len(loops) == 3 * 8
    assert [c["coordinate"] for c in loops[:8]] == [22.5 + 45 * k for k in range(8)]
    # The damping tolerance takes up what friction it can at speed; at a reversal the
    # viscous force vanishes and friction does not: at 0.8 m/s the calibrated misfit is
    # largest in the four sectors next to the reversals.
    fast = [c for c in loops if c["test"] == "sine_0.8.csv"]
    by_size = sorted(fast, key=lambda c: -abs(c["measured"] - c["predicted_calibrated"]))
    assert {c["coordinate"] for c in by_size[:4]} == {22.5, 157.5, 202.5, 337.5}
    assert report["verdict"]["accepted"] == ["friction"]
    friction = next(e for e in report["effects"] if e["accepted"])
    assert friction["parameters"]["friction.coulomb"] == pytest.approx(30.0, rel=0.15)
    assert max(abs(c["z_explained"]) for c in loops) < 4.0
    # Six steady cycles per record, no drift: none is reported.
    assert len(report["cycle_index"]) == 3 * 2
    assert all(abs(trend["drift_z"]) < 3.5 for trend in report["cycle_index"])


def test_a_force_drifting_over_the_cycles_is_reported_as_a_drift(tmp_path, truth):
    """2 % more force each cycle (the oil cooling, say): the cycle-index view shows it."""
    from acausal.diagnose.calibrate import observations_of
    from acausal.diagnose.diagnosis import cycle_cells, drift

    folder = sine_records(tmp_path, truth, coulomb=0.0, drift_per_cycle=0.02)
    observations = observations_of(load_measurement_set(folder), loops=True)
    # The model's steady cycle: each record's last-cycle peak predicted exactly.
    cells = [
        Cell("force_velocity", p.test, p.direction, p.velocity, p.measured_force(0.0),
             p.measured_force(0.0), 0.01 * p.measured_force(0.0), 0.0, f"{p.test}@{p.velocity:g}")
        for p in observations.points
    ]  # fmt: skip
    trends = drift(cycle_cells(cells, observations))
    assert len(trends) == 6
    for trend in trends:
        # The faded-in first cycle is not a steady one: cycles 2–6 of the record.
        assert trend["cycles"] == 5
        # Expected: a slope of 2 z a cycle, √10 times that over its error, ± 1.
        assert trend["drift_z"] > 3.5
        assert trend["percent_per_cycle"] == pytest.approx(2.0, abs=0.8)


def test_a_wide_positive_range_is_also_probed_at_its_geometric_middle():
    from acausal.diagnose.diagnosis import _probes

    assert _probes(0.0, 0.9) == [0.45]  # a null of 0: halfway only
    assert _probes(-20.0, 40.0) == [10.0]
    halfway, geometric = _probes(1.0e-5, 5.0e-3)
    assert halfway == pytest.approx(2.505e-3) and geometric == pytest.approx(math.sqrt(5.0e-8))
    assert _probes(5.0e-3, 1.0e-5)[1] == pytest.approx(geometric)


def test_the_fit_jacobian_differences_then_meets_the_secant_condition_until_refreshed():
    """Differenced: exact on a linear map. Updated: J·Δx = Δr for the step taken (Broyden),
    at most BROYDEN_UPDATES times before it differences again; a Gauss–Newton gain on a
    linear map is the reduction its bounded step truly gives."""
    from acausal.diagnose import diagnosis

    rng = np.random.default_rng(3)
    matrix = rng.normal(size=(7, 3))
    offset = rng.normal(size=7)
    calls = []

    def residuals(x):
        calls.append(np.array(x))
        return matrix @ x + offset + np.array([x[0] ** 2, 0, 0, 0, 0, 0, 0])

    jacobian = diagnosis._Jacobian(residuals, residuals, np.ones(3))
    start = np.array([0.2, 0.5, 0.5])
    first = jacobian(start)
    assert len(calls) == 4 and jacobian.exact_at(start)
    np.testing.assert_allclose(first[:, 1:], matrix[:, 1:], atol=1e-12)
    point = start
    for update in range(1, diagnosis.BROYDEN_UPDATES + 1):
        moved = point + rng.uniform(-0.1, 0.1, 3)
        calls.clear()
        updated = jacobian(moved)
        assert len(calls) == 1 and jacobian.updates == update and not jacobian.exact_at(moved)
        np.testing.assert_allclose(
            updated @ (moved - point), residuals(moved) - residuals(point), atol=1e-12
        )
        point = moved
    calls.clear()
    jacobian(point + 0.01)
    assert len(calls) == 4 and jacobian.updates == 0
    # r(x) = A(x − x*) + e with e orthogonal to A's columns: the best point is x*.
    best = np.array([0.3, 0.8, 0.6])
    noise = rng.normal(size=7)
    noise -= matrix @ np.linalg.lstsq(matrix, noise, rcond=None)[0]
    at_middle = matrix @ (np.full(3, 0.5) - best) + noise
    gain = diagnosis._gauss_newton_gain(matrix, at_middle, np.full(3, 0.5), np.zeros(3), np.ones(3))
    assert gain == pytest.approx(0.5 * (at_middle @ at_middle - noise @ noise), rel=1e-6)
    # The bounds hold the step: x* outside [0, 1]³ cannot be reached.
    outside = matrix @ (np.full(3, 0.5) - 3 * best) + noise
    bounded = diagnosis._gauss_newton_gain(
        matrix, outside, np.full(3, 0.5), np.zeros(3), np.ones(3)
    )
    assert 0.0 < bounded < 0.5 * (outside @ outside - noise @ noise)


def test_a_fit_that_ends_worse_than_the_hypothesis_it_extends_starts_again_from_there(
    tmp_path, truth, monkeypatch
):
    """The smaller hypothesis's optimum, the added effect at its null, is a point of the
    larger one: a fit from screening's start that ends worse (here cut short at a
    friction far too large) starts again there and ends no worse."""
    from acausal.diagnose import diagnosis
    from acausal.diagnose.calibrate import observations_of
    from acausal.diagnose.effects import get_effect

    measurement = load_measurement_set(measured(tmp_path / "set", truth, coulomb=0.0))
    model = acausal.load(measurement.assembly).compile()
    observations = observations_of(measurement)
    baseline = diagnosis.Hypothesis(
        model, {"damper.d": 1000.0}, {}, {"damper.d": 0.05}, assembly=measurement.assembly
    )
    smaller = diagnosis.fit(baseline, observations)
    assert smaller.cost == pytest.approx(
        0.5
        * sum(c.z**2 for c in diagnosis.cells_of(baseline, {}, smaller.deviations, observations))
        + 0.5 * (2.0 * smaller.deviations["damper.d"] / 0.05) ** 2
    )
    scored = diagnosis.Scored(baseline, smaller, [], [], [])
    larger = diagnosis._with_effect(scored, "friction", get_effect("friction"), measurement)
    high = larger.ranges["friction.coulomb"][1]
    larger.starts = {"friction.coulomb": high}
    start_cells = diagnosis.cells_of(
        larger, {"friction.coulomb": high}, smaller.deviations, observations
    )
    assert 0.5 * sum(c.z**2 for c in start_cells) > smaller.cost + 100.0
    # One evaluation and no continuation: a fit ends where it starts.
    monkeypatch.setattr(diagnosis, "MAX_HYPOTHESIS_EVALUATIONS", 1)
    monkeypatch.setattr(diagnosis, "FIT_RESTARTS", 0)
    at_nested = diagnosis.fit(dataclasses.replace(larger, starts={}), observations, smaller)
    assert at_nested.cost == pytest.approx(smaller.cost, rel=1e-6)
    result = diagnosis.fit(larger, observations, smaller)
    assert result.cost <= smaller.cost + diagnosis.FIT_TOLERANCE
    assert result.values["friction.coulomb"] < 0.01 * high
