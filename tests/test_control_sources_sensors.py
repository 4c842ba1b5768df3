"""Rig signal blocks end to end: the PID controller, the sine source and the ideal sensors.

Each assembly is compiled once per module; hypothesis varies its parameters through
``simulate(parameters=...)`` on the same compiled model.
"""

from __future__ import annotations

import numpy as np
import pytest
from assembly_files import compile_in_new_folder
from hypothesis import given, settings
from hypothesis import strategies as st

from acausal import Component, Parameter, Port, Variable, der
from acausal.model import registry
from acausal.model.domains import SIGNAL


class FirstOrderPlant(Component):
    """tau·der(y) = K·u - y: a first-order lag from signal input u to signal output y."""

    input = Port(SIGNAL, direction="input")
    output = Port(SIGNAL, direction="output")
    gain = Parameter(1.0)
    tau = Parameter(0.1, unit="s", bounds=(0.0, None))
    y = Variable(start=0.0)

    def equations(self):
        return [
            self.tau * der(self.y) - (self.gain * self.input.u - self.y),
            self.output.u - self.y,
        ]


@pytest.fixture(scope="module", autouse=True)
def first_order_plant():
    """Register the test's own plant component for this module only."""
    with pytest.MonkeyPatch.context() as monkeypatch:
        monkeypatch.setitem(
            registry.COMPONENTS.in_process, "test_first_order_plant", FirstOrderPlant
        )
        yield


# -- PID -------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def pid_loop(tmp_path_factory):
    assembly = {
        "description": "PID around a first-order plant, step reference",
        "components": {
            "ref": {"type": "sine_source", "parameters": {"amplitude": 0.0, "offset": 1.0}},
            "pid": {"type": "pid", "parameters": {"error_scale": 1.0}},
            "plant": {"type": "test_first_order_plant"},
        },
        "connections": [
            ["ref.output", "pid.reference"],
            ["pid.command", "plant.input"],
            ["plant.output", "pid.measurement"],
        ],
        "outputs": {"y": "plant.y", "command": "pid.command.u", "error": "pid.error"},
    }
    return compile_in_new_folder(tmp_path_factory, "pid_loop", assembly)


@settings(max_examples=6)
@given(
    kp=st.floats(0.2, 3.0),
    ki=st.floats(10.0, 50.0),
    kd=st.floats(0.0, 0.02),
    plant_gain=st.floats(0.5, 2.0),
    step=st.floats(-1.0, 1.0).filter(lambda x: abs(x) > 0.05),
)
def test_pid_tracks_a_step_with_zero_steady_state_error(pid_loop, kp, ki, kd, plant_gain, step):
    """Integral action removes the steady-state error for any plant gain.

    Closed loop with the plant tau·y' = K·u - y and PI(D): the characteristic polynomial
    tau·s² + (1 + K·Kp)·s + K·Ki (plus a fast filtered-derivative pole) is stable for
    positive gains; its slowest root is about -K·Ki/(1 + K·Kp) <= -1.1/s here, so after
    10 s the error has decayed by e^-11 at least. The command settles at step/K, inside
    the ±5 smooth limits, so the tanh saturation does not bias the result.
    """
    parameters = {
        "pid.proportional": kp,
        "pid.integral": ki,
        "pid.derivative": kd,
        "pid.output_min": -5.0,
        "pid.output_max": 5.0,
        "plant.gain": plant_gain,
        "ref.offset": step,
    }
    result = pid_loop.simulate(15.0, parameters=parameters, rtol=1e-8, sample_rate=50)
    assert abs(result["y"][-1] - step) <= 1e-5 * abs(step)
    assert abs(result["error"][-1]) <= 1e-5 * abs(step)
    assert result["command"][-1] == pytest.approx(step / plant_gain, rel=1e-4)


def test_pid_proportional_only_leaves_the_textbook_offset(pid_loop):
    """Without integral action y settles at K·Kp/(1 + K·Kp)·r: the sign and scale of P.

    error_scale = 10 multiplies the loop gain by 10 (error read in "mm" of a "cm"
    signal); limits ±1000 keep tanh within 1e-6 of linear.
    """
    kp, k, r, scale = 0.3, 1.5, 0.8, 10.0
    parameters = {
        "pid.proportional": kp,
        "pid.integral": 0.0,
        "pid.error_scale": scale,
        "pid.output_min": -1000.0,
        "pid.output_max": 1000.0,
        "plant.gain": k,
        "ref.offset": r,
    }
    result = pid_loop.simulate(5.0, parameters=parameters, rtol=1e-9, sample_rate=50)
    loop = k * kp * scale
    assert result["y"][-1] == pytest.approx(loop / (1 + loop) * r, rel=1e-5)


def test_pid_output_saturates_smoothly(pid_loop):
    """An unreachable reference drives the command to the upper limit, never beyond it.

    (tanh rounds to exactly 1.0 in floating point far beyond the limit, hence <=.)
    """
    parameters = {
        "pid.output_min": -0.2,
        "pid.output_max": 0.2,
        "plant.gain": 1.0,
        "ref.offset": 1.0,
        "pid.proportional": 2.0,
        "pid.integral": 5.0,
    }
    result = pid_loop.simulate(3.0, parameters=parameters, rtol=1e-8, sample_rate=100)
    assert np.all(result["command"] <= 0.2) and np.all(result["command"] > 0.0)
    assert result["command"][-1] == pytest.approx(0.2, rel=1e-9)
    assert result["y"][-1] == pytest.approx(0.2, rel=1e-4)


@pytest.fixture(scope="module")
def pid_open(tmp_path_factory):
    assembly = {
        "description": "PID with a sine reference and a constant measurement (open loop)",
        "components": {
            "ref": {"type": "sine_source"},
            "meas": {"type": "constant"},
            "pid": {"type": "pid"},
        },
        "connections": [["ref.output", "pid.reference"], ["meas.output", "pid.measurement"]],
        "outputs": {"command": "pid.command.u", "raw": "pid.raw_command"},
    }
    return compile_in_new_folder(tmp_path_factory, "pid_open", assembly)


@settings(max_examples=5)
@given(
    kp=st.floats(0.0, 2.0),
    ki=st.floats(0.0, 2.0),
    kd=st.floats(0.0, 0.2),
    ff=st.floats(-1.0, 1.0),
    tf=st.floats(1.0e-3, 0.1),
    scale=st.floats(1.0, 1000.0),
    limit=st.floats(0.5, 5.0),
)
def test_pid_open_loop_terms(pid_open, kp, ki, kd, ff, tf, scale, limit):
    """Each term of the control law, checked against its closed form on a sine error.

    r = 0.4·sin(2πt) m, measurement 0.1: e = scale·(r - 0.1), ∫e in closed form, the
    filtered derivative D·(e - lag)/T_f with T_f·lag' = e - lag from scipy, FF on the
    reference value, then command = mid + half·tanh((raw - mid)/half) with asymmetric
    limits (-limit/2, limit).
    """
    from scipy.integrate import solve_ivp

    parameters = {
        "ref.amplitude": 0.4,
        "ref.frequency": 1.0,
        "meas.value": 0.1,
        "pid.proportional": kp / scale,
        "pid.integral": ki / scale,
        "pid.derivative": kd / scale,
        "pid.feed_forward": ff / scale,
        "pid.derivative_time_constant": tf,
        "pid.error_scale": scale,
        "pid.output_min": -limit / 2,
        "pid.output_max": limit,
    }
    result = pid_open.simulate(2.0, parameters=parameters, rtol=1e-10, sample_rate=100)
    t = result.time
    w = 2 * np.pi
    error = scale * (0.4 * np.sin(w * t) - 0.1)
    integral = scale * (0.4 * (1 - np.cos(w * t)) / w - 0.1 * t)
    lag = solve_ivp(
        lambda tt, y: [(scale * (0.4 * np.sin(w * tt) - 0.1) - y[0]) / tf],
        (0.0, 2.0),
        [0.0],
        t_eval=t,
        rtol=1e-11,
        atol=1e-12 * scale,
        method="LSODA",
    ).y[0]
    raw = (
        kp * error + ki * integral + kd * (error - lag) / tf + ff * scale * 0.4 * np.sin(w * t)
    ) / scale
    peak = np.max(np.abs(raw)) + 1e-3
    np.testing.assert_allclose(result["raw"], raw, atol=1e-6 * peak)
    mid, half = limit / 4, 3 * limit / 4
    np.testing.assert_allclose(
        result["command"], mid + half * np.tanh((result["raw"] - mid) / half), atol=1e-12 * limit
    )


# -- sine source and mechanical sensors -----------------------------------------------


@pytest.fixture(scope="module")
def sensed(tmp_path_factory):
    assembly = {
        "description": "sine force through a load cell onto a mass; sensors on the mass and a chamber",
        "components": {
            "signal": {"type": "sine_source"},
            "push": {"type": "force_source"},
            "cell": {"type": "force_sensor"},
            "body": {"type": "mass"},
            "lvdt": {"type": "position_sensor"},
            "speed": {"type": "velocity_sensor"},
            "accel": {"type": "acceleration_sensor"},
            "p_signal": {"type": "sine_source"},
            "supply": {"type": "pressure_source"},
            "orifice": {"type": "orifice"},
            "chamber": {"type": "chamber", "start": {"port.p": 1.0e6}},
            "gauge": {"type": "pressure_sensor"},
        },
        "connections": [
            ["signal.output", "push.force"],
            ["push.flange", "cell.flange_a"],
            ["cell.flange_b", "body.flange", "lvdt.flange", "speed.flange", "accel.flange"],
            ["p_signal.output", "supply.pressure"],
            ["supply.port", "orifice.a"],
            ["orifice.b", "chamber.port", "gauge.port"],
        ],
        "outputs": {
            "force": "cell.force.u",
            "position": "lvdt.position.u",
            "velocity": "speed.velocity.u",
            "acceleration": "accel.acceleration.u",
            "pressure": "gauge.pressure.u",
            "chamber_pressure": "chamber.port.p",
            "mass_velocity": "body.v",
        },
    }
    return compile_in_new_folder(tmp_path_factory, "sensed", assembly)


@settings(max_examples=5)
@given(
    amplitude=st.floats(1.0, 100.0),
    frequency=st.floats(0.5, 5.0),
    phase=st.floats(-np.pi, np.pi),
    offset=st.floats(-10.0, 10.0),
    m=st.floats(0.5, 20.0),
)
def test_sensors_read_force_motion_and_pressure(sensed, amplitude, frequency, phase, offset, m):
    """The load cell reads the source force, the accelerometer F/m, LVDT and velocity the motion.

    F(t) = offset + A·sin(ωt + φ) from the sine source; from rest at 0,
    v = (offset·t + A/ω·(cos φ - cos(ωt + φ)))/m and
    s = (offset·t²/2 + A/ω·(t·cos φ - (sin(ωt + φ) - sin φ)/ω))/m.
    The pressure gauge reads the chamber pressure (which moves, fed through an
    orifice) and draws no flow, so it does not change it.
    """
    parameters = {
        "signal.amplitude": amplitude,
        "signal.frequency": frequency,
        "signal.phase": phase,
        "signal.offset": offset,
        "body.m": m,
        "p_signal.offset": 2.0e6,
        "p_signal.amplitude": 5.0e5,
        "p_signal.frequency": 2.0,
    }
    result = sensed.simulate(1.0, parameters=parameters, rtol=1e-9, sample_rate=200)
    t = result.time
    w = 2 * np.pi * frequency
    force = offset + amplitude * np.sin(w * t + phase)
    velocity = (offset * t + amplitude / w * (np.cos(phase) - np.cos(w * t + phase))) / m
    position = (
        offset * t**2 / 2
        + amplitude / w * (t * np.cos(phase) - (np.sin(w * t + phase) - np.sin(phase)) / w)
    ) / m
    scale = abs(offset) + amplitude
    np.testing.assert_allclose(result["force"], force, atol=1e-9 * scale)
    np.testing.assert_allclose(result["acceleration"], force / m, atol=1e-7 * scale / m)
    peak_v = np.max(np.abs(velocity))
    np.testing.assert_allclose(result["velocity"], velocity, atol=1e-6 * peak_v)
    np.testing.assert_allclose(result["mass_velocity"], velocity, atol=1e-6 * peak_v)
    np.testing.assert_allclose(result["position"], position, atol=1e-6 * np.max(np.abs(position)))
    np.testing.assert_allclose(result["pressure"], result["chamber_pressure"], rtol=1e-12)
    assert np.ptp(result["pressure"]) > 1.0e5


@pytest.fixture(scope="module")
def driven(tmp_path_factory):
    assembly = {
        "description": "a position source moves a mass through a load cell",
        "components": {
            "drive": {"type": "position_source"},
            "cell": {"type": "force_sensor"},
            "body": {"type": "mass", "parameters": {"m": 2.5}},
            "lvdt": {"type": "position_sensor"},
        },
        "connections": [
            ["drive.flange", "cell.flange_a"],
            ["cell.flange_b", "body.flange", "lvdt.flange"],
        ],
        "inputs": {"position": {"to": "drive.position"}},
        "outputs": {"force": "cell.force.u", "position": "lvdt.position.u"},
    }
    return compile_in_new_folder(tmp_path_factory, "driven", assembly)


def test_load_cell_on_a_position_driven_mass(driven):
    """The load cell reads m·ẍ when a sampled motion drives the mass through it.

    Index reduction differentiates the input twice (spline derivatives) through the
    rigid sensor; the sign is the documented one: the drive side pushes the mass side
    along +s when ẍ > 0.
    """
    omega = 2 * np.pi * 2.0
    times = np.linspace(0.0, 1.5, 3001)
    result = driven.simulate(
        1.0, inputs={"position": (times, 0.01 * np.sin(omega * times))}, sample_rate=200
    )
    inside = (result.time > 0.05) & (result.time < 0.95)
    expected = -2.5 * 0.01 * omega**2 * np.sin(omega * result.time)
    peak = 2.5 * 0.01 * omega**2
    np.testing.assert_allclose(result["force"][inside], expected[inside], atol=1e-3 * peak)
    np.testing.assert_allclose(result["position"], 0.01 * np.sin(omega * result.time), atol=1e-9)


def test_velocity_and_acceleration_sensors_on_a_position_source(tmp_path_factory):
    """Sensors on a node whose position an input fixes read the input's derivatives.

    Index reduction differentiates the input (twice for the accelerometer); the
    compiled spline supplies the derivatives, so the readings match ω·cos(ωt) and
    -ω²·sin(ωt) to the spline's accuracy. (This once failed state selection: a
    derivative link to a non-candidate was required to be demoted.)
    """
    assembly = {
        "components": {
            "drive": {"type": "position_source"},
            "speed": {"type": "velocity_sensor"},
            "accel": {"type": "acceleration_sensor"},
        },
        "connections": [["drive.flange", "speed.flange", "accel.flange"]],
        "inputs": {"position": {"to": "drive.position"}},
        "outputs": {"velocity": "speed.velocity.u", "acceleration": "accel.acceleration.u"},
    }
    model = compile_in_new_folder(tmp_path_factory, "speed_on_input", assembly)
    omega = 2 * np.pi * 1.5
    times = np.linspace(0.0, 1.2, 2401)
    result = model.simulate(
        1.0, inputs={"position": (times, np.sin(omega * times))}, sample_rate=100
    )
    inside = (result.time > 0.05) & (result.time < 0.95)
    np.testing.assert_allclose(
        result["velocity"][inside], omega * np.cos(omega * result.time[inside]), atol=1e-6 * omega
    )
    np.testing.assert_allclose(
        result["acceleration"][inside],
        -(omega**2) * np.sin(omega * result.time[inside]),
        atol=1e-3 * omega**2,
    )
