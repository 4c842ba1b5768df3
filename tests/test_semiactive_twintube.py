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
from acausal.model.symbols import der
from components.semiactive import ProportionalValve

R_N2, T, BETA, RHO0, P_REF = 296.8, 309.0, 1.6e9, 870.0, 1.0e5
K = 0.7 * math.sqrt(2 * 870.0)  # Cd·sqrt(2ρ) of the defaults
SINK = 1.0e6
MAIN_STAGE_LAG = 1.0e-3  # τ_m default [s]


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
        # after the start transient (the chamber's µs, the closed main stage opening within
        # τ_m = 1 ms), Δp follows p_set up: non-decreasing in time
        pa = result["pa"][t > 5 * MAIN_STAGE_LAG]
        assert np.all(np.diff(pa) >= -1e-6 * pa[1:])
    assert settled[1] > settled[0] + 0.9 * 2.5e6 * (currents[1] - currents[0])


# -- proportional valve: fed by an imposed flow, no volume upstream ------------------------


@pytest.fixture(scope="module")
def flow_fed_valve(tmp_path_factory):
    """A mass flow of 0.1005 ± 0.0995 kg/s (5 Hz) straight into the valve, drained into 10 bar.

    No chamber: Δp is left to the Newton solve of the flow law. The current, 1.05 ±
    0.75 A at 2 Hz, sweeps p_set between 0.95 and 4.7 MPa, up and down past the
    operating Δp; near the flow minima (1 g/s, less than the bleed passes at p_set) Δp
    falls below p_set, so the relief knee is crossed in both directions. (A quasi-static
    main stage failed here at the first crossing: its flow is flat below p_set, so a
    Newton guess there diverged.)
    """
    assembly = {
        "components": {
            "source": {
                "type": "equations",
                "parameters": {"mean": 0.1005, "amplitude": 0.0995, "frequency": 5.0},
                "ports": {"port": "hydraulic"},
                "equations": ["port.m_flow = -(mean + amplitude*sin(2*pi*frequency*time))"],
            },
            "valve": {
                "type": "proportional_valve",
                "start": {"setting": {"start": 1.05, "fixed": True}},
            },
            "sink": {"type": "sine_pressure", "parameters": {"mean": SINK, "amplitude": 0.0}},
            "coil": {
                "type": "sine_source",
                "parameters": {"amplitude": 0.75, "frequency": 2.0, "offset": 1.05},
            },
        },
        "connections": [
            ["source.port", "valve.a"],
            ["valve.b", "sink.port"],
            ["coil.output", "valve.current"],
        ],
        "outputs": {"pa": "valve.a.p", "flow": "valve.a.m_flow", "set": "valve.set_pressure"},
    }
    return acausal.load(
        write_assembly(tmp_path_factory.mktemp("cvsa"), "flow_fed", assembly)
    ).compile()


def test_valve_fed_by_an_imposed_flow_runs_through_the_relief_knee(flow_fed_valve):
    """One second runs; Δp crosses p_set both ways; at the flow peaks Δp is the relief law."""
    result = flow_fed_valve.simulate(1.0, rtol=1e-8, sample_rate=4000)
    t, dp, flow, p_set = result.time, result["pa"] - SINK, result["flow"], result["set"]
    assert np.all(dp > 0.0)
    below = (dp < p_set)[t > 0.1]
    assert below.any() and not below.all()
    assert np.count_nonzero(np.diff(below.astype(int))) >= 8, "crosses p_set each flow cycle"
    for peak_time in (0.25, 0.45, 0.65, 0.85):  # flow maxima, after the start transient
        k = int(np.argmin(np.abs(t - peak_time)))
        expected = brentq(
            lambda d, ps=p_set[k], q=flow[k]: relief_flow(d, ps) - q, p_set[k] + 2e4, 5e7
        )
        # the 1 ms main-stage lag against p_set sweeping at 2 Hz: a small lag error
        assert dp[k] == pytest.approx(expected, rel=5e-3)


# -- proportional valve: flow law at random states -----------------------------------------


@pytest.fixture(scope="module")
def flow_law():
    """a.m_flow(Δp, opening), its steady form in Δp and p_set, and the steady opening.

    Defaults substituted; the steady opening solves the main-stage equation with
    der(opening) = 0.
    """
    valve = ProportionalValve("v")
    content = valve.content()
    numbers = {p.symbol: p.value for p in content.parameters}
    symbols = {s.name: s for e in content.equations for s in e.free_symbols}
    main_stage, flow_equation = content.equations[2], content.equations[3]
    flow = (symbols["v.a.m_flow"] - flow_equation).subs(numbers)
    dp, ps, opening = sympy.symbols("dp ps opening", real=True)
    pressures = {symbols["v.a.p"]: dp + SINK, symbols["v.b.p"]: SINK}
    flow = flow.subs(pressures).subs(symbols["v.opening"], opening)
    steady = main_stage.subs(der(symbols["v.opening"]), 0).subs(numbers).subs(pressures)
    steady = steady.subs({symbols["v.set_pressure"]: ps, symbols["v.opening"]: opening})
    demanded = opening - steady  # τ_m·der(opening) = demanded - opening
    assert opening not in demanded.free_symbols, "the main stage must be linear in its opening"
    return flow, flow.subs(opening, demanded), demanded, dp, ps, opening


@settings(max_examples=15, deadline=None)
@given(
    # At a resolution of 1 mPa: pressures 5e-324 Pa apart give flows equal in floating point.
    pressures=st.lists(
        st.floats(-8e6, 8e6).map(lambda p: round(p, 3)), min_size=2, max_size=8, unique=True
    ),
    set_pressure=st.floats(0.0, 5e6),
    opening=st.floats(0.0, 0.999),
)
def test_flow_is_monotonic_odd_and_dissipative(flow_law, pressures, set_pressure, opening):
    """Over random Δp: Δp·ṁ >= 0, ṁ strictly increasing in Δp, odd, at any fixed opening and
    in steady state; the steady ṁ falls as p_set rises (the steady opening is in [0, 1))."""
    at_opening, steady, steady_opening, dp, ps, x = flow_law

    def fixed(d):
        return float(at_opening.subs({dp: d, x: opening}))

    def settled(d, p_set=set_pressure):
        return float(steady.subs({dp: d, ps: p_set}))

    ordered = sorted(pressures)
    for m in (fixed, settled):
        flows = [m(d) for d in ordered]
        for d, q in zip(ordered, flows, strict=True):
            assert d * q >= 0.0
            assert m(-d) == pytest.approx(-q, rel=1e-12, abs=1e-18)
        assert all(b > a for a, b in zip(flows, flows[1:], strict=False))
    for d in ordered:
        assert abs(settled(d, set_pressure + 1e5)) <= abs(settled(d)) * (1 + 1e-12)
        assert 0.0 <= float(steady_opening.subs({dp: d, ps: set_pressure})) < 1.0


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
