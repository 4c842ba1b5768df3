"""Semi-active proportional valve and twin-tube reserve chamber.

Reference formulas are written here independently of the components: the relief-valve
flow from the plain square-root law outside its regularised regions, the emulsion
density from phase volumes, the gas law p·V^n = const.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy
from assembly_files import write_assembly
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

import acausal
from components.semiactive import ProportionalValve

R_N2, T, BETA, RHO0, P_REF = 296.8, 309.0, 1.6e9, 870.0, 1.0e5
K = 0.7 * math.sqrt(2 * 870.0)  # Cd·sqrt(2ρ) of the defaults
SINK = 1.0e6


def mixture_density(p, ratio=1e-8):
    """1 kg of oil plus `ratio` kg of N2 (isothermal ideal gas) over their summed volume."""
    p = np.asarray(p, dtype=float)
    oil_volume = 1.0 / (RHO0 * np.exp((p - P_REF) / BETA))
    return (1.0 + ratio) / (oil_volume + ratio * R_N2 * T / p)


def relief_flow(dp, set_pressure, a_max=2e-5, span=1e6, bleed=1e-7):
    """Valve mass flow for Δp >= p_set + 2·w_p (smooth_ramp exact) and Δp >= p_tr."""
    opening = a_max * (dp - set_pressure) / span
    area = bleed + opening * a_max / math.sqrt(opening**2 + a_max**2)
    return K * area * math.sqrt(dp)


# -- proportional valve: flow-driven rig ---------------------------------------------------


@pytest.fixture(scope="module")
def valve_rig(tmp_path_factory):
    """A mass-flow source feeds 1 cm³ of oil drained by the valve into 10 bar; constant current.

    The small chamber makes the upstream pressure a state (a pure flow source joined to
    the valve would leave it to a Newton solve across the flat bleed-only branch); its
    time constant V·dρ/dp/(dṁ/dΔp) is microseconds, so the valve flow equals the source
    flow once settled.
    """
    assembly = {
        "components": {
            "source": {
                "type": "equations",
                "parameters": {"mass_flow": 0.087},
                "ports": {"port": "hydraulic"},
                "equations": ["port.m_flow = -mass_flow"],
            },
            "volume": {
                "type": "oil_chamber",
                "parameters": {"volume": 1e-6},
                "start": {"port.p": {"start": 1.45e6, "fixed": True}},
            },
            "valve": {
                "type": "proportional_valve",
                "start": {"setting": {"start": 0.0, "fixed": True}},
            },
            "sink": {"type": "sine_pressure", "parameters": {"mean": SINK, "amplitude": 0.0}},
            "coil": {"type": "constant", "parameters": {"value": 1.0}},
        },
        "connections": [
            ["source.port", "volume.port", "valve.a"],
            ["valve.b", "sink.port"],
            ["coil.output", "valve.current"],
        ],
        "outputs": {"pa": "valve.a.p", "setting": "valve.setting", "flow": "valve.a.m_flow"},
    }
    return acausal.load(
        write_assembly(tmp_path_factory.mktemp("cvsa"), "valve", assembly)
    ).compile()


@settings(max_examples=3, deadline=None)
@given(
    currents=st.sampled_from([(0.3, 1.0), (0.8, 1.8), (0.3, 1.8)]),
    mass_flow=st.sampled_from([0.0435, 0.087, 0.174]),
    tau=st.sampled_from([5e-3, 1e-2]),
)
def test_pressure_drop_rises_with_current_and_lag_is_first_order(
    valve_rig, currents, mass_flow, tau
):
    """At a fixed flow the settled Δp rises with the current and equals the relief law.

    The setting follows a current step from 0 as i·(1 - exp(-t/τ)); τ is recovered by a
    log-linear fit. The settled Δp is the root of the independently written relief law
    with p_set = p_min + k_i·i (0.2 MPa + 2.5 MPa/A·i).
    """
    settled = []
    for current in currents:
        result = valve_rig.simulate(
            12 * tau,
            parameters={
                "coil.value": current,
                "source.mass_flow": mass_flow,
                "valve.time_constant": tau,
            },
            rtol=1e-9,
            sample_rate=20.0 / tau,
        )
        t, x = result.time, result["setting"]
        np.testing.assert_allclose(x, current * (1 - np.exp(-t / tau)), rtol=1e-5, atol=1e-7)
        window = (t > 0.2 * tau) & (t < 3 * tau)
        slope = np.polyfit(t[window], np.log(1 - x[window] / current), 1)[0]
        assert -1 / slope == pytest.approx(tau, rel=1e-4)
        assert result["flow"][-1] == pytest.approx(mass_flow, rel=1e-6)
        dp = result["pa"][-1] - SINK
        p_set = 2e5 + 2.5e6 * x[-1]  # the lag has 12 time constants to settle: exp(-12)
        expected = brentq(lambda d, ps=p_set: relief_flow(d, ps) - mass_flow, p_set + 2e4, 5e7)
        assert dp == pytest.approx(expected, rel=1e-6)
        settled.append(dp)
        # after the chamber's µs start transient, Δp follows p_set up: non-decreasing in time
        pa = result["pa"][1:]
        assert np.all(np.diff(pa) >= -1e-6 * pa[1:])
    assert settled[1] > settled[0] + 0.9 * 2.5e6 * (currents[1] - currents[0])


# -- proportional valve: flow law at random states -----------------------------------------


@pytest.fixture(scope="module")
def flow_law():
    """a.m_flow as a sympy expression of Δp and p_set with default parameters substituted."""
    valve = ProportionalValve("v")
    content = valve.content()
    numbers = {p.symbol: p.value for p in content.parameters}
    symbols = {s.name: s for e in content.equations for s in e.free_symbols}
    flow = (symbols["v.a.m_flow"] - content.equations[2]).subs(numbers)
    dp, ps = sympy.symbols("dp ps", real=True)
    flow = flow.subs({symbols["v.a.p"]: dp + SINK, symbols["v.b.p"]: SINK})
    return flow.subs(symbols["v.set_pressure"], ps), dp, ps


@settings(max_examples=15, deadline=None)
@given(
    pressures=st.lists(st.floats(-8e6, 8e6), min_size=2, max_size=8, unique=True),
    set_pressure=st.floats(0.0, 5e6),
)
def test_flow_is_monotonic_odd_and_dissipative(flow_law, pressures, set_pressure):
    """Over random Δp: Δp·ṁ >= 0, ṁ strictly increasing in Δp, odd; and ṁ falls as p_set rises."""
    flow, dp, ps = flow_law

    def m(d, p_set=set_pressure):
        return float(flow.subs({dp: d, ps: p_set}))

    ordered = sorted(pressures)
    flows = [m(d) for d in ordered]
    for d, q in zip(ordered, flows, strict=True):
        assert d * q >= 0.0
        assert m(-d) == pytest.approx(-q, rel=1e-12, abs=1e-18)
        assert abs(m(d, set_pressure + 1e5)) <= abs(q) * (1 + 1e-12)
    assert all(b > a for a, b in zip(flows, flows[1:], strict=False))


# -- reserve chamber -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def reserve_rig(tmp_path_factory):
    """A 0.1 l oil chamber at 100 bar empties through an orifice into a small reserve."""
    assembly = {
        "components": {
            "high": {
                "type": "oil_chamber",
                "parameters": {"volume": 1e-4},
                "start": {"port.p": {"start": 1e7, "fixed": True}},
            },
            "orifice": {"type": "orifice", "parameters": {"area": 1e-7}},
            "reserve": {
                "type": "reserve_chamber",
                "parameters": {"volume": 1.2e-5, "charge_gas_volume": 2e-6},
                "start": {"port.p": {"start": 2.5e5, "fixed": True}},
            },
        },
        "connections": [["high.port", "orifice.a"], ["orifice.b", "reserve.port"]],
        "outputs": {"p1": "high.port.p", "pr": "reserve.port.p"},
    }
    return acausal.load(
        write_assembly(tmp_path_factory.mktemp("twin"), "reserve", assembly)
    ).compile()


@settings(max_examples=3, deadline=None)
@given(
    n=st.sampled_from([1.0, 1.4]),
    charge=st.sampled_from([(2.5e5, 2e-6), (1.5e5, 3e-6), (4e5, 1.5e-6)]),
)
def test_reserve_gas_law_and_oil_mass(reserve_rig, n, charge):
    """Oil mass Σρ(p)·V_oil is constant, p·V_g^n is the charge constant, V_o + V_g = V_t.

    The reserve pressure must rise markedly (the gas is compressed by the inflow).
    """
    p0, vg0 = charge
    result = reserve_rig.simulate(
        0.2,
        parameters={
            "reserve.polytropic_exponent": n,
            "reserve.charge_pressure": p0,
            "reserve.charge_gas_volume": vg0,
        },
        rtol=1e-9,
        sample_rate=2000,
        record=["reserve.gas_volume", "reserve.oil_volume"],
    )
    p1, pr = result["p1"], result["pr"]
    vg, vo = result["reserve.gas_volume"], result["reserve.oil_volume"]
    assert pr[-1] > 1.3 * pr[0], "the gas must be compressed"
    np.testing.assert_allclose(pr * vg**n, p0 * vg0**n, rtol=1e-9)
    np.testing.assert_allclose(vo + vg, 1.2e-5, rtol=1e-12)
    mass = mixture_density(p1) * 1e-4 + mixture_density(pr) * vo
    drift = np.max(np.abs(mass - mass[0])) / mass[0]
    assert drift < 1e-7, f"relative mass drift {drift:.3g}"


# -- base valve (existing parts) on the reserve --------------------------------------------


@pytest.fixture(scope="module")
def base_valve_rig(tmp_path_factory):
    """Compression chamber pressure (sine, 1–23 bar) | base valve | reserve (2.5 bar).

    The base valve is the assembly recommended for twin-tube dampers: a shim_stack_valve
    (compression → reserve, port a on the compression side) in parallel with a
    check_valve (intake, reserve → compression, port a on the reserve side).
    """
    assembly = {
        "components": {
            "compression": {
                "type": "sine_pressure",
                "parameters": {"mean": 1.2e6, "amplitude": 1.1e6, "frequency": 10.0},
            },
            "base_compression": {"type": "shim_stack_valve"},
            "base_intake": {
                "type": "check_valve",
                "parameters": {"crack_pressure": 1e4, "open_pressure": 3e4},
            },
            "reserve": {
                "type": "reserve_chamber",
                "start": {"port.p": {"start": 2.5e5, "fixed": True}},
            },
        },
        "connections": [
            ["compression.port", "base_compression.a", "base_intake.b"],
            ["base_compression.b", "base_intake.a", "reserve.port"],
        ],
        "outputs": {"pr": "reserve.port.p", "pc": "compression.port.p"},
    }
    return acausal.load(write_assembly(tmp_path_factory.mktemp("twin"), "base", assembly)).compile()


def test_base_valve_assembly_on_the_reserve(base_valve_rig):
    """Compression flow fills the reserve, intake flow drains it; oil mass change = ∫ṁ.

    Each valve passes flow only in its own direction (leak aside), and the reserve's
    oil mass ρ(p)·V_o changes by exactly the time integral of its port flow.
    """
    from scipy.integrate import cumulative_trapezoid

    result = base_valve_rig.simulate(
        0.2,
        rtol=1e-9,
        sample_rate=20000,
        record=[
            "reserve.oil_volume",
            "reserve.port.m_flow",
            "base_compression.a.m_flow",
            "base_intake.a.m_flow",
        ],
    )
    into_reserve = result["reserve.port.m_flow"]
    compression = result["base_compression.a.m_flow"]
    intake = result["base_intake.a.m_flow"]
    assert compression.max() > 1e-2 and intake.max() > 1e-2, "both valves must pass oil"
    assert compression.min() > -1e-3 * compression.max()
    assert intake.min() > -1e-3 * intake.max()
    np.testing.assert_allclose(into_reserve, compression - intake, atol=1e-12)
    mass = mixture_density(result["pr"]) * result["reserve.oil_volume"]
    passed = cumulative_trapezoid(into_reserve, result.time, initial=0.0)
    scale = np.max(np.abs(passed))
    assert scale > 1e-3
    np.testing.assert_allclose(mass - mass[0], passed, atol=1e-4 * scale)
    assert result["pr"].min() > 1e5 and result["pr"].max() < 1e6
