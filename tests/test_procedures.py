"""The generic test procedures (acausal.procedures) on a stand-in assembly and synthetic signals."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import acausal
from acausal.errors import InputDataError
from acausal.procedures import run_procedure, signals
from acausal.procedures.force_velocity import force_velocity, write_force_velocity_csv
from acausal.procedures.nvh import psd_read_out
from acausal.procedures.stress import basquin_life

DAMPING = 1000.0  # N·s/m

STAND_IN = """\
description: Stand-in for the procedure tests, a position source driving a damper and a spring
components:
  frame: {type: fixed}
  actuator: {type: position_source}
  damper: {type: damper, parameters: {d: 1000.0}}
  spring: {type: spring, parameters: {c: 0.0, s_rel0: 0.0}}
  accelerometer: {type: acceleration_sensor}
connections:
  - [frame.flange, damper.flange_a, spring.flange_a]
  - [actuator.flange, damper.flange_b, spring.flange_b, accelerometer.flange]
inputs:
  displacement_command: {to: actuator.position, default: 0.0, unit: m}
outputs:
  force: actuator.flange.f
  stroke: actuator.flange.s
  rod_acceleration: accelerometer.acceleration.u
  shim_stress_rebound: damper.flange_b.f
  shim_stress_compression: damper.flange_a.f
"""


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    path = tmp_path_factory.mktemp("procedures") / "stand_in.yaml"
    path.write_text(STAND_IN)
    return acausal.load(path).compile()


class Scaled:
    """A model wrapper whose stroke (and force) lag the command by a gain: a compliant rig."""

    def __init__(self, model, gain):
        self.model, self.gain = model, gain
        self.inputs, self.outputs = model.inputs, model.outputs
        self.metadata = model.metadata

    def simulate(self, stop_time, inputs, **options):
        times, values = inputs["displacement_command"]
        return self.model.simulate(
            stop_time, inputs={"displacement_command": (times, self.gain * values)}, **options
        )


# -- signals ------------------------------------------------------------------------------
def test_noise_has_exact_peak_to_peak_and_is_reproducible():
    times, values = signals.band_limited_noise(6.0, seed=7)
    assert values.max() - values.min() == pytest.approx(0.010, abs=1e-15)
    assert np.array_equal(values, signals.band_limited_noise(6.0, seed=7)[1])
    assert not np.array_equal(values, signals.band_limited_noise(6.0, seed=8)[1])
    assert times[1] - times[0] == pytest.approx(1 / 5120)
    assert values[0] == 0.0 and abs(values[-1]) < 1e-6  # faded in and out


def test_noise_is_band_limited():
    from scipy.signal import welch

    _, values = signals.band_limited_noise(26.0)
    # A fine, low-leakage Welch spectrum (0.3 Hz bins, Blackman–Harris) of the command itself.
    grid, density = welch(values, fs=5120, window="blackmanharris", nperseg=16384)
    passband = np.median(density[(grid > 2) & (grid < 48)])
    above = density[grid > 60].max()
    assert 10 * np.log10(above / passband) <= -40.0


def test_psd_read_out_of_white_noise_of_known_variance():
    # White noise of variance σ² sampled at fs has a one-sided density 2σ²/fs.
    sample_rate, sigma = 5120.0, 3.0
    noise = np.random.default_rng(1).normal(0.0, sigma, int(26 * sample_rate))
    levels = psd_read_out(noise, sample_rate)
    expected = 10 * np.log10(2 * sigma**2 / sample_rate)
    assert len(levels) == 34
    assert np.mean(levels) == pytest.approx(expected, abs=0.25)  # about ±6 % in the mean
    assert np.max(np.abs(levels - expected)) < 1.0  # each bin within ±1 dB


def test_sine_command_starts_at_rest_and_is_a_sine_after_the_fade():
    times, values = signals.sine_command(0.025, 2.0, 3, 2000.0)
    velocity = signals.central_difference(values, 2000.0)
    assert values[0] == 0.0 and abs(velocity[0]) < 1e-3
    late = times >= 0.5
    assert np.allclose(values[late], 0.025 * np.sin(4 * np.pi * times[late]), atol=1e-12)
    with pytest.raises(InputDataError):
        signals.sine_command(0.025, 2.0, 1, 2000.0)


def test_basquin_life_against_a_hand_computation():
    # σ_peak 900, σ_pre 100 MPa: σ_a = 400, σ_m = 500, σ_ar = 400/(1 − 500/1800) = 553.846…
    # N = (553.846/2000)^(1/−0.1) = (0.276923)^−10 = 3.7706e5 (by hand: ln N = −10·ln 0.276923)
    expected = math.exp(-10 * math.log(400 / (1 - 500 / 1800) / 2000))
    assert basquin_life(900.0, 100.0) == pytest.approx(expected, rel=1e-12)
    assert expected == pytest.approx(3.7706e5, rel=1e-4)
    assert basquin_life(100.0, 100.0) is None
    assert basquin_life(3800.0, 0.0) == 0.0


# -- procedures on the stand-in -----------------------------------------------------------
def test_force_velocity_of_a_linear_damper(model):
    table = run_procedure(model, "fv")
    assert list(table) == [
        "velocity",
        "rebound",
        "compression",
        "achieved_velocity",
        "force_at_peak_velocity",
    ]
    assert table["velocity"] == [0.13, 0.26, 0.39, 0.52, 1.05, 1.57]
    for direction in ("rebound", "compression"):
        assert np.allclose(table[direction], DAMPING * np.array(table["velocity"]), rtol=0.02)
        assert np.allclose(table["achieved_velocity"][direction], table["velocity"], rtol=0.01)
        assert np.allclose(
            table["force_at_peak_velocity"][direction],
            DAMPING * np.array(table["velocity"]),
            rtol=0.02,
        )
    json.dumps(table)


def test_force_velocity_of_damper_spring_and_static_force(model):
    # F = d·ẋ + c·(x − s_rel0): the static force −c·s_rel0 is removed at mid-stroke, and the
    # largest |d·ẋ + c·x| over a half-cycle of x = X·sin ωt is X·√((dω)² + c²) (not at peak velocity).
    stiffness, unstretched = 20_000.0, 0.05
    parameters = {"spring.c": stiffness, "spring.s_rel0": unstretched}
    result = force_velocity(model, parameters, velocities=(0.26, 1.05))
    for point in result.points:
        omega = 2 * math.pi * point.frequency
        exact = point.amplitude * math.hypot(DAMPING * omega, stiffness)
        # The load-cell output here is the force on the actuator, the reaction: its sign is +c·s_rel0.
        assert abs(point.static_force) == pytest.approx(stiffness * unstretched, rel=1e-3)
        for direction in ("rebound", "compression"):
            assert point.force[direction] == pytest.approx(exact, rel=0.005)
            assert point.force_at_peak_velocity[direction] == pytest.approx(
                DAMPING * point.target_velocity, rel=0.01
            )


def test_amplitude_correction_reaches_one_percent(model):
    # The stroke achieves only 80 % of the command: the correction must scale it by 1.25.
    table = force_velocity(Scaled(model, 0.8), velocities=(0.52,))
    point = table.points[0]
    assert point.iterations >= 2
    assert point.amplitude == pytest.approx(0.025 / 0.8, rel=0.01)
    for direction in ("rebound", "compression"):
        assert point.achieved_velocity[direction] == pytest.approx(0.52, rel=0.01)


def test_nvh_keys_and_levels(model):
    table = run_procedure(model, "nvh", duration=4.0)
    assert list(table) == ["frequency", "psd_dB"]
    assert table["frequency"] == list(range(70, 401, 10))
    assert len(table["psd_dB"]) == 34 and all(np.isfinite(table["psd_dB"]))
    json.dumps(table)


def test_stress_keys_and_values(model):
    table = run_procedure(model, "stress")
    assert list(table) == ["velocity", "rebound_MPa", "compression_MPa", "life_cycles"]
    assert list(table["life_cycles"]) == ["rebound", "compression"]
    assert table["velocity"] == [1.5, 2.0, 2.5]
    # The stand-in's "stress" is the damper tension in Pa: peak d·v, preload −d·v.
    expected = DAMPING * np.array(table["velocity"]) / 1e6
    assert np.allclose(table["rebound_MPa"], expected, rtol=0.01)
    assert np.allclose(table["compression_MPa"], expected, rtol=0.01)
    for peak, life in zip(table["rebound_MPa"], table["life_cycles"]["rebound"], strict=True):
        assert life == pytest.approx(basquin_life(peak, -peak), rel=0.02)
    json.dumps(table)


def test_missing_output_is_named(model):
    class Without:
        inputs, outputs, metadata = model.inputs, ["force", "stroke"], {"title": "x.yaml"}

    with pytest.raises(InputDataError, match="rod_acceleration"):
        run_procedure(Without(), "nvh")
    with pytest.raises(InputDataError, match="shim_stress_rebound"):
        run_procedure(Without(), "stress")


def test_malformed_design_and_unknown_procedure_are_refused(model):
    with pytest.raises(acausal.AcausalError, match="unknown key 'd' in 'design'"):
        acausal.run_procedure(model, "fv", design={"d": [1, 2]})
    with pytest.raises(acausal.AcausalError, match="no procedure"):
        run_procedure(model, "fvv")


def test_figures_and_csv(model, tmp_path):
    from acausal.procedures import plots

    result = force_velocity(model, velocities=(0.26, 0.52))
    table = result.to_json()
    plots.plot_force_velocity(table, tmp_path / "fv.png", tolerance=0.1)
    plots.plot_force_displacement(result.loops, tmp_path / "loops.png")
    plots.plot_psd({"frequency": [70, 80], "psd_dB": [-20.0, -21.0]}, tmp_path / "psd.png")
    plots.plot_stress(
        {"velocity": [1.5, 2.0], "rebound_MPa": [1.0, 2.0], "compression_MPa": [1.0, 1.5]},
        tmp_path / "stress.png",
    )
    for name in ("fv", "loops", "psd", "stress"):
        assert (tmp_path / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
    write_force_velocity_csv(table, tmp_path / "fv.csv")
    lines = (tmp_path / "fv.csv").read_text().splitlines()
    assert lines[0] == "velocity,direction,force"
    assert len(lines) == 5 and lines[1].split(",")[:2] == ["0.26", "rebound"]
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "fv.csv",
        "fv.png",
        "loops.png",
        "psd.png",
        "stress.png",
    ]


def test_asymmetric_response_converges_on_the_mean_and_fails_per_direction():
    # A response with a constant velocity offset of 3 %: its mean peak is right, each side is not.
    def run(amplitude):
        time = np.linspace(0.0, 1.0, 1001)
        velocity = amplitude / 0.025 * np.cos(2 * np.pi * time) + 0.03
        stroke = np.cumsum(velocity) / 1000
        return None, signals.last_cycle(time, stroke, velocity, 1.0)

    corrected = signals.correct_amplitude(run, 1.0, 0.025)
    assert corrected.iterations == 1 and corrected.achieved["rebound"] == pytest.approx(1.03)
    with pytest.raises(InputDataError, match="not reached"):
        signals.correct_amplitude(run, 1.0, 0.025, both_directions=True)


def test_simulate_procedure_command_writes_table_figures_and_csv(model, tmp_path, capsys):
    """``acausal simulate ASSEMBLY --procedure fv --json`` prints the fv dict and writes its files."""
    from acausal.cli import main

    path = tmp_path / "stand_in.yaml"
    path.write_text(STAND_IN)
    arguments = [str(path), "--procedure", "fv", "--velocities", "0.26", "--out", str(tmp_path)]
    assert main(["simulate", *arguments, "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["velocity"] == [0.26]
    assert set(printed) == {
        "velocity",
        "rebound",
        "compression",
        "achieved_velocity",
        "force_at_peak_velocity",
    }
    assert json.loads((tmp_path / "fv.json").read_text()) == printed
    assert (tmp_path / "fv.csv").exists() and (tmp_path / "fv_loops.png").exists()
    # A procedure sets its own duration, and simulate without one needs --stop-time.
    assert main(["simulate", *arguments, "--stop-time", "1"]) == 1
    assert main(["simulate", str(path)]) == 1


ASYMMETRIC = """\
description: A damper twice as hard in compression, with a constant gas force, on a position source
components:
  actuator: {type: position_source}
  unit:
    type: equations
    parameters: {rebound: 1000.0, compression: 2000.0, gas: 300.0}
    ports: {flange: translational}
    equations:
      - "flange.f = -gas + ifelse(der(flange.s) > 0, rebound, compression)*der(flange.s)"
connections:
  - [actuator.flange, unit.flange]
inputs:
  displacement_command: {to: actuator.position, default: 0.0, unit: m}
outputs:
  force: unit.flange.f
  stroke: actuator.flange.s
"""


def test_force_velocity_keeps_a_damper_asymmetric(tmp_path):
    """Rebound and compression forces stay apart, and the static (gas) force is removed.

    The force is -300 N at rest, plus 1000·v in extension and 2000·v in compression;
    the read-out must give 1000·v and 2000·v, not their mean.
    """
    path = tmp_path / "asymmetric.yaml"
    path.write_text(ASYMMETRIC)
    result = force_velocity(acausal.load(path).compile(), velocities=(0.26, 1.05))
    for point in result.points:
        assert point.static_force == pytest.approx(-300.0, abs=1e-6)
        assert point.force["rebound"] == pytest.approx(1000.0 * point.target_velocity, rel=0.02)
        assert point.force["compression"] == pytest.approx(2000.0 * point.target_velocity, rel=0.02)
