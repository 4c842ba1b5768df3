"""Servo-hydraulic rig: actuator oil mass and energy, valve flow law, closed-loop tracking.

* A blocked actuator (pressure gauges on both ports, which draw no flow; body fixed,
  rod free) released with unequal chamber pressures oscillates on its oil column. Its
  oil mass is constant to integration accuracy, and its energy (kinetic plus the oil's
  compression energy) only decreases, by exactly what friction and leakage dissipate.
* A servo valve with a held command between fixed pressures passes the rated-flow law.
* A PID (Table 2 structure, error in mm), the valve and the actuator track a slow
  sampled sine displacement command.
"""

from __future__ import annotations

import numpy as np
import pytest
from assembly_files import compile_in_new_folder
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import cumulative_simpson

RHO0, BETA, P_REF = 870.0, 1.5e9, 1.0e5


def density(p):
    return RHO0 * np.exp((p - P_REF) / BETA)


# -- blocked actuator -------------------------------------------------------------------

P_A0, P_B0 = 6.0e6, 2.0e6


@pytest.fixture(scope="module")
def blocked(tmp_path_factory):
    assembly = {
        "description": "blocked actuator released with unequal chamber pressures",
        "components": {
            "frame": {"type": "fixed"},
            "actuator": {
                "type": "double_acting_actuator",
                "start": {"port_a.p": P_A0, "port_b.p": P_B0},
            },
            "gauge_a": {"type": "pressure_sensor"},
            "gauge_b": {"type": "pressure_sensor"},
        },
        "connections": [
            ["actuator.body", "frame.flange"],
            ["actuator.port_a", "gauge_a.port"],
            ["actuator.port_b", "gauge_b.port"],
        ],
        "outputs": {
            "p_a": "gauge_a.pressure.u",
            "p_b": "gauge_b.pressure.u",
            "x": "actuator.x",
            "v": "actuator.v",
            "force": "actuator.force",
        },
    }
    return compile_in_new_folder(tmp_path_factory, "blocked", assembly)


@settings(max_examples=5)
@given(
    friction=st.floats(10.0, 3000.0),
    leakage=st.floats(0.0, 3.0e-11),
    area_b=st.floats(2.0e-4, 5.0e-4),
    mass=st.floats(5.0, 20.0),
)
def test_blocked_actuator_conserves_oil_and_dissipates(blocked, friction, leakage, area_b, mass):
    """Oil mass is constant; stored energy falls by exactly friction plus leakage dissipation.

    M = ρ_A·V_A + ρ_B·V_B with V_A = V0 + A_A·x, V_B = V0 - A_B·x. For ρ = ρ0·exp((p - p_ref)/β)
    the compression energy of a chamber is U = -(p + β)·V (dU/dt = -p·dV/dt - β·ṁ/ρ), so
    E = m·v²/2 + U_A + U_B obeys dE/dt = -b·v² - β·ṁ_leak·(1/ρ_B - 1/ρ_A) <= 0: the leak
    runs from the higher to the lower pressure, hence from the denser oil, so both terms
    dissipate.
    Proves the force sign (oil pushes the piston, which compresses the other chamber:
    a bounded oscillation, no growth), passivity of friction and leakage, and that the
    chamber mass balances carry the moving-volume terms with the right signs.
    Unequal areas break the symmetry so a sign error in one chamber would show.
    """
    parameters = {
        "actuator.friction": friction,
        "actuator.leakage": leakage,
        "actuator.area_b": area_b,
        "actuator.piston_mass": mass,
    }
    result = blocked.simulate(0.3, parameters=parameters, rtol=1e-9, sample_rate=20000)
    p_a, p_b, x, v = result["p_a"], result["p_b"], result["x"], result["v"]
    assert p_a[0] == pytest.approx(P_A0) and p_b[0] == pytest.approx(P_B0)
    v_a = 9.32e-5 + 3.73e-4 * x
    v_b = 9.32e-5 - area_b * x
    oil = density(p_a) * v_a + density(p_b) * v_b
    assert np.max(np.abs(oil - oil[0])) <= 1e-7 * oil[0]
    assert np.ptp(x) > 1e-5, "the piston must move"
    energy = 0.5 * mass * v**2 - (p_a + BETA) * v_a - (p_b + BETA) * v_b
    leak = RHO0 * leakage * (p_a - p_b)
    power = friction * v**2 + BETA * leak * (1 / density(p_b) - 1 / density(p_a))
    assert np.all(power >= 0.0)
    dissipated = cumulative_simpson(power, x=result.time, initial=0.0)
    scale = 0.5 * (P_A0 - P_B0) ** 2 * 9.32e-5 / BETA  # order of the released energy, J
    assert np.max(np.diff(energy)) <= 1e-6 * scale
    np.testing.assert_allclose(energy + dissipated - energy[0], 0.0, atol=1e-4 * scale)
    np.testing.assert_allclose(
        result["force"],
        p_a * 3.73e-4 - p_b * area_b - friction * v,
        rtol=1e-9,
        atol=1e-9 * (P_A0 * 3.73e-4),
    )


def test_oil_column_frequency(blocked):
    """Without leakage the blocked piston rings at ω_h = sqrt(β·A²·(1/V_A + 1/V_B)/m).

    Paper rig: 1.5e9 Pa, 3.73e-4 m², 9.32e-5 m³ per chamber, 10 kg: k_h = 4.5e6 N/m,
    107 Hz (damper-physics.md §0). Measured from the zero crossings of v over 0.3 s;
    friction 10 N·s/m changes it by a factor 1 - ζ²/2 with ζ < 1e-3. The chambers'
    stiffness at 4 MPa mean pressure differs from the small-signal value by
    (p - p_ref)/β ~ 0.3 % through ρ(p) and the volumes, hence the 1 % bound.
    """
    result = blocked.simulate(
        0.3, parameters={"actuator.leakage": 0.0}, rtol=1e-9, sample_rate=50000
    )
    v = result["v"]
    crossings = result.time[1:][(v[:-1] < 0) & (v[1:] >= 0)]
    measured = (len(crossings) - 1) / (crossings[-1] - crossings[0])
    k_h = 1.5e9 * 3.73e-4**2 * (2 / 9.32e-5)
    expected = np.sqrt(k_h / 10.0) / (2 * np.pi)
    assert expected == pytest.approx(107.0, rel=0.01)
    assert measured == pytest.approx(expected, rel=0.01)


# -- servo valve flow law -----------------------------------------------------------------


@pytest.fixture(scope="module")
def valve_bench(tmp_path_factory):
    def source(name, value):
        return {
            f"{name}_signal": {
                "type": "sine_source",
                "parameters": {"amplitude": 0.0, "offset": value},
            },
            name: {"type": "pressure_source"},
        }

    components = {"cmd": {"type": "sine_source", "parameters": {"amplitude": 0.0}}}
    connections = [["cmd.output", "valve.command"]]
    for name, value in (("ps", 21.0e6), ("pt", 1.0e5), ("pa", 8.0e6), ("pb", 5.0e6)):
        components.update(source(name, value))
        connections.append([f"{name}_signal.output", f"{name}.pressure"])
    components["valve"] = {"type": "servo_valve"}
    connections += [
        ["ps.port", "valve.supply"],
        ["pt.port", "valve.tank"],
        ["pa.port", "valve.port_a"],
        ["pb.port", "valve.port_b"],
    ]
    assembly = {
        "description": "servo valve between four fixed pressures",
        "components": components,
        "connections": connections,
        "outputs": {
            "m_s": "valve.supply.m_flow",
            "m_t": "valve.tank.m_flow",
            "m_a": "valve.port_a.m_flow",
            "m_b": "valve.port_b.m_flow",
            "spool": "valve.spool",
        },
    }
    return compile_in_new_folder(tmp_path_factory, "valve_bench", assembly)


@settings(max_examples=5)
@given(command=st.floats(-1.0, 1.0).filter(lambda c: abs(c) > 0.01))
def test_servo_valve_rated_flow_law(valve_bench, command):
    """After the spool settles (150 Hz, ζ 0.8: ~10 ms), flows follow Q = K_v·x·sqrt(Δp).

    K_v = Q_rated/sqrt(Δp_rated/2); at x = 1 and 3.5 MPa per land it passes exactly the
    rated 63 L/min. With x > 0 oil goes P → A and B → T; mass is conserved across the
    valve. The leakage term G·Δp is added to every land.
    """
    result = valve_bench.simulate(
        0.1, parameters={"cmd.offset": command}, rtol=1e-9, sample_rate=100
    )
    assert result["spool"][-1] == pytest.approx(command, rel=1e-6)
    k = 63.0 / 60000.0 / np.sqrt(3.5e6)
    g = 1.0e-13
    ps, pt, pa, pb = 21.0e6, 1.0e5, 8.0e6, 5.0e6
    xp, xm = max(command, 0.0), max(-command, 0.0)
    q_pa = k * xp * np.sqrt(ps - pa) + g * (ps - pa)
    q_at = k * xm * np.sqrt(pa - pt) + g * (pa - pt)
    q_pb = k * xm * np.sqrt(ps - pb) + g * (ps - pb)
    q_bt = k * xp * np.sqrt(pb - pt) + g * (pb - pt)
    expected = {
        "m_s": RHO0 * (q_pa + q_pb),
        "m_t": -RHO0 * (q_at + q_bt),
        "m_a": -RHO0 * (q_pa - q_at),
        "m_b": -RHO0 * (q_pb - q_bt),
    }
    for name, value in expected.items():
        assert result[name][-1] == pytest.approx(value, rel=1e-6), name
    total = sum(result[name][-1] for name in expected)
    assert abs(total) <= 1e-12 * abs(expected["m_s"])


# -- closed loop --------------------------------------------------------------------------


@pytest.fixture(scope="module")
def rig_loop(tmp_path_factory):
    assembly = {
        "description": "PID + servo valve + actuator tracking a sampled displacement command",
        "components": {
            "frame": {"type": "fixed"},
            "ps_signal": {
                "type": "sine_source",
                "parameters": {"amplitude": 0.0, "offset": 21.0e6},
            },
            "pt_signal": {"type": "sine_source", "parameters": {"amplitude": 0.0, "offset": 1.0e5}},
            "supply": {"type": "pressure_source"},
            "tank": {"type": "pressure_source"},
            "valve": {"type": "servo_valve"},
            "actuator": {
                "type": "double_acting_actuator",
                "start": {"port_a.p": 10.55e6, "port_b.p": 10.55e6},
            },
            "lvdt": {"type": "position_sensor"},
            "pid": {"type": "pid"},
        },
        "connections": [
            ["ps_signal.output", "supply.pressure"],
            ["pt_signal.output", "tank.pressure"],
            ["supply.port", "valve.supply"],
            ["tank.port", "valve.tank"],
            ["valve.port_a", "actuator.port_a"],
            ["valve.port_b", "actuator.port_b"],
            ["actuator.body", "frame.flange"],
            ["actuator.rod", "lvdt.flange"],
            ["lvdt.position", "pid.measurement"],
            ["pid.command", "valve.command"],
        ],
        "inputs": {"displacement": {"to": "pid.reference", "default": 0.0, "unit": "m"}},
        "outputs": {"x": "actuator.x", "command": "pid.command.u", "p_a": "actuator.port_a.p"},
    }
    return compile_in_new_folder(tmp_path_factory, "rig_loop", assembly)


@settings(max_examples=3)
@given(amplitude=st.floats(1.0e-3, 1.0e-2), frequency=st.floats(0.2, 1.0))
def test_rig_tracks_a_slow_sine(rig_loop, amplitude, frequency):
    """A slow (0.2-1 Hz, 1-10 mm) displacement command is followed within 3 % (at 0.5 Hz).

    The PID runs with its defaults, the paper's Table 2 gains read as error in mm and
    command normalised to ±1 (P = 0.052 /mm, I = 0.1 /(mm·s), D = FF = 0). The valve's
    velocity gain is ~4.9 m/s per unit command at 21 MPa supply, so the loop gain is
    ~250 rad/s, below the oil column (107 Hz, damped mainly by the cross-port leakage).
    The type-1 velocity lag, 2π·f·X/250 (0.06 mm at 0.5 Hz, 5 mm), sets the bound; the stable,
    accurate result also proves the loop's signs (positive error → positive command →
    flow into A → rod moves along +s). Observed: 0.054 mm at 0.5 Hz, 5 mm.
    """
    times = np.linspace(0.0, 4.5, 4501)
    reference = amplitude * np.sin(2 * np.pi * frequency * times)
    result = rig_loop.simulate(
        4.0, inputs={"displacement": (times, reference)}, rtol=1e-6, sample_rate=500
    )
    t = result.time
    expected = amplitude * np.sin(2 * np.pi * frequency * t)
    after = t > 1.0
    error = np.max(np.abs(result["x"][after] - expected[after]))
    bound = 0.03 * amplitude * max(1.0, frequency / 0.5)  # the lag error grows with velocity
    assert error < bound, f"tracking error {error * 1e3:.3f} mm"
    assert np.max(np.abs(result["command"])) < 0.5
