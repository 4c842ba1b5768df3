"""Oil components: emulsion law, mass conservation, seal leakage passivity, check valve.

Reference formulas here are written independently of :mod:`components.oil`: the
emulsion density from phase masses and volumes, the valve flow from the plain
square-root law outside its regularised regions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy
from assembly_files import write_assembly
from hypothesis import example, given, settings
from hypothesis import strategies as st

import acausal
from acausal.model.symbols import der
from components.oil import (
    MovingWallChamber,
    SealLeakage,
    emulsion_density,
)

R_N2, T, BETA, RHO0, P_REF = 296.8, 309.0, 1.6e9, 870.0, 1.0e5


def mixture_density(p, ratio):
    """1 kg of oil plus `ratio` kg of N2 (isothermal ideal gas) over their summed volume."""
    p = np.asarray(p, dtype=float)
    oil_volume = 1.0 / (RHO0 * np.exp((p - P_REF) / BETA))
    gas_volume = ratio * R_N2 * T / p
    return (1.0 + ratio) / (oil_volume + gas_volume)


def _floats(expression):
    return float(sympy.N(expression))


# -- emulsion law --------------------------------------------------------------------------


@settings(max_examples=20, deadline=None)
@given(p=st.floats(1.0e2, 1.0e7), ratio=st.sampled_from([1e-10, 1e-8, 1e-6, 1e-4]))
def test_emulsion_density_law(p, ratio):
    """ρ(p) equals the phase-volume mixture; its slope is the exact derivative; gas softens it.

    With the ratio → 0 the density and the effective bulk modulus tend to the pure
    liquid's (ρ0·exp((p - p_ref)/β) and β); with gas β_eff = ρ/(dρ/dp) is lower.
    """
    rho, slope = emulsion_density(p, RHO0, P_REF, BETA, ratio, R_N2, T)
    assert _floats(rho) == pytest.approx(float(mixture_density(p, ratio)), rel=1e-12)
    h = 1e-3 * p
    numeric = (mixture_density(p + h, ratio) - mixture_density(p - h, ratio)) / (2 * h)
    assert _floats(slope) == pytest.approx(float(numeric), rel=2e-5)
    pure_rho, pure_slope = emulsion_density(p, RHO0, P_REF, BETA, 0.0, R_N2, T)
    assert _floats(pure_rho) == pytest.approx(RHO0 * math.exp((p - P_REF) / BETA), rel=1e-14)
    assert _floats(pure_rho / pure_slope) == pytest.approx(BETA, rel=1e-14)
    assert _floats(rho / slope) < BETA
    tiny = ratio * 1e-6
    tiny_rho, _ = emulsion_density(p, RHO0, P_REF, BETA, tiny, R_N2, T)
    # gas volume / liquid volume bounds the relative density loss: → 0 with the ratio
    bound = tiny * R_N2 * T * _floats(pure_rho) / p
    assert 0.0 <= _floats(1 - tiny_rho / pure_rho) <= 1.01 * bound + 1e-14


# -- mass conservation in a closed network -------------------------------------------------

VOLUMES = (2.0e-5, 5.0e-5, 1.0e-5)
STARTS = (3.0e6, 1.0e5, 6.0e5)


@pytest.fixture(scope="module")
def network(tmp_path_factory):
    """c1 -orifice- c2 -check valve- c3 -orifice- c1 and a moving-wall pair on a mass.

    The pair (cA on the -s side, cB on the +s side of a 1 kg piston) is joined to c1
    and c3 by orifices, so flows, wall motion and the volume change all move mass.
    """
    components = {}
    for i, (volume, start) in enumerate(zip(VOLUMES, STARTS, strict=True), start=1):
        components[f"c{i}"] = {
            "type": "oil_chamber",
            "parameters": {"volume": volume},
            "start": {"port.p": {"start": start, "fixed": True}},
        }
    components["o12"] = {"type": "orifice", "parameters": {"area": 1e-7}}
    components["valve"] = {"type": "check_valve", "parameters": {"open_area": 1e-7}}
    components["o31"] = {"type": "orifice", "parameters": {"area": 1e-7}}
    for name, orientation, start in (("cA", 1.0, 2.0e6), ("cB", -1.0, 1.0e6)):
        components[name] = {
            "type": "moving_wall_chamber",
            "parameters": {"volume": 1e-5, "area": 1e-4, "orientation": orientation},
            "start": {"port.p": {"start": start, "fixed": True}},
        }
    components["piston"] = {"type": "mass", "parameters": {"m": 1.0}}
    components["o1A"] = {"type": "orifice", "parameters": {"area": 1e-8}}
    components["o3B"] = {"type": "orifice", "parameters": {"area": 1e-8}}
    assembly = {
        "components": components,
        "connections": [
            ["c1.port", "o12.a", "o31.b", "o1A.a"],
            ["o12.b", "c2.port", "valve.a"],
            ["valve.b", "c3.port", "o31.a", "o3B.a"],
            ["o1A.b", "cA.port"],
            ["o3B.b", "cB.port"],
            ["cA.flange", "cB.flange", "piston.flange"],
        ],
        "outputs": {"p1": "c1.port.p", "p2": "c2.port.p", "p3": "c3.port.p"},
    }
    return acausal.load(
        write_assembly(tmp_path_factory.mktemp("oil"), "network", assembly)
    ).compile()


@settings(max_examples=3, deadline=None)
@given(
    ratio=st.sampled_from([1e-8, 1e-5]),
    area=st.sampled_from([5e-8, 2e-7]),
)
def test_closed_network_conserves_oil_mass(network, ratio, area):
    """Σ ρ(p_i)·V_i is constant to solver tolerance while pressures equalise by a lot.

    ρ is the independent phase-volume formula; the moving-wall volumes are recorded.
    Proves the density-based balances (fixed and moving wall, the emulsion slope and
    the ρ·der(V) term) and the restrictions pass mass without loss or creation.
    """
    parameters = {}
    for name in ("c1", "c2", "c3", "cA", "cB"):
        parameters[f"{name}.gas_oil_mass_ratio"] = ratio
    for name in ("o12", "o31"):
        parameters[f"{name}.area"] = area
    result = network.simulate(
        0.05,
        parameters=parameters,
        rtol=1e-9,
        sample_rate=2000,
        record=["cA.port.p", "cB.port.p", "cA.volume_now", "cB.volume_now"],
    )
    mass = sum(mixture_density(result[f"p{i}"], ratio) * VOLUMES[i - 1] for i in range(1, 4)) + sum(
        mixture_density(result[f"{c}.port.p"], ratio) * result[f"{c}.volume_now"]
        for c in ("cA", "cB")
    )
    assert result["p1"][0] == pytest.approx(STARTS[0])
    assert np.ptp(result["p1"]) > 1e5, "the pressures must move"
    assert np.ptp(result["cA.volume_now"]) > 1e-9, "the wall must move"
    drift = np.max(np.abs(mass - mass[0])) / mass[0]
    assert drift < 1e-6, f"relative mass drift {drift:.3g}"


# -- seal leakage --------------------------------------------------------------------------


def _seal_laws(values):
    """Q (a→b, m³/s) and F (N) from the component's equations at given numbers."""
    seal = SealLeakage("seal")
    equations = seal.content().equations
    symbols = {s.name: s for e in equations for s in e.free_symbols}
    numbers = {symbols[f"seal.{k}"]: v for k, v in values.items() if f"seal.{k}" in symbols}
    q = sympy.solve(equations[1], symbols["seal.a.m_flow"])[0].subs(numbers)
    f = sympy.solve(equations[3], symbols["seal.flange_b.f"])[0].subs(numbers)
    return float(q) / values["density"], float(f)


DEFAULTS = {
    "diameter": 0.036,
    "gap": 1e-5,
    "length": 0.01,
    "eccentricity": 0.0,
    "viscosity": 0.013,
    "density": 870.0,
}


def test_seal_leakage_matches_the_reference_example():
    """D 36 mm, h 10 µm, L 10 mm, μ 0.013 Pa·s, 2 MPa: 1.4e-7 m³/s (reference §2)."""
    q, f = _seal_laws({**DEFAULTS, "a.p": 2.1e6, "b.p": 1e5, "v": 0.0})
    assert q == pytest.approx(1.4e-7, rel=0.05)
    assert f == pytest.approx(math.pi * 0.036 * 1e-5 * 2e6 / 2, rel=1e-12)
    q, f = _seal_laws({**DEFAULTS, "a.p": 1e5, "b.p": 1e5, "v": 0.1})
    assert q == pytest.approx(-math.pi * 0.036 * 1e-5 * 0.1 / 2, rel=1e-12)
    assert f == pytest.approx(0.013 * math.pi * 0.036 * 0.01 * 0.1 / 1e-5, rel=1e-12)


@settings(max_examples=25, deadline=None)
@given(
    dp=st.floats(-5e6, 5e6),
    v=st.floats(-3.0, 3.0),
    gap=st.floats(2e-6, 5e-5),
    eccentricity=st.floats(0.0, 0.9),
    viscosity=st.floats(1e-3, 0.1),
)
@example(dp=2.18382057578154e-16, v=6.8e-235, gap=3.35e-05, eccentricity=0.0, viscosity=0.0625)
def test_seal_leakage_dissipates(dp, v, gap, eccentricity, viscosity):
    """Δp·Q + F·v >= 0 at any state, and equals the two dissipation integrals of the film."""
    values = {
        **DEFAULTS,
        "gap": gap,
        "eccentricity": eccentricity,
        "viscosity": viscosity,
        "a.p": 1e7 + dp,
        "b.p": 1e7,
        "v": v,
    }
    q, f = _seal_laws(values)
    # The Δp the law sees: a.p - b.p, not dp (1e7 + 2e-16 is 1e7; a CI draw found it).
    dp = values["a.p"] - values["b.p"]
    power = dp * q + f * v
    D, L = DEFAULTS["diameter"], DEFAULTS["length"]
    expected = math.pi * D * gap**3 * (1 + 1.5 * eccentricity**2) * dp**2 / (
        12 * viscosity * L
    ) + viscosity * math.pi * D * L * v**2 / (gap * math.sqrt(1 - eccentricity**2))
    # Non-negative up to the round-off of its cross terms.
    assert power >= -1e-12 * (abs(dp * q) + abs(f * v))
    assert power == pytest.approx(expected, rel=1e-7, abs=1e-12)


# -- check valve ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def valve_rig(tmp_path_factory):
    """A check valve between a sine pressure (±3 bar about 10 bar) and a constant 10 bar."""
    assembly = {
        "components": {
            "up": {"type": "sine_pressure", "parameters": {"mean": 1e6, "amplitude": 3e5}},
            "down": {"type": "sine_pressure", "parameters": {"mean": 1e6, "amplitude": 0.0}},
            "valve": {"type": "check_valve"},
        },
        "connections": [["up.port", "valve.a"], ["valve.b", "down.port"]],
        "outputs": {"flow": "valve.a.m_flow", "p": "up.port.p"},
    }
    return acausal.load(write_assembly(tmp_path_factory.mktemp("oil"), "valve", assembly)).compile()


@settings(max_examples=3, deadline=None)
@given(leak=st.sampled_from([1e-10, 1e-9]), crack=st.sampled_from([2e4, 5e4]))
def test_check_valve_passes_one_way(valve_rig, leak, crack):
    """Forward above full-open: Cd·A_open·sqrt(2ρΔp); reverse: only Cd·A_leak·sqrt(2ρ|Δp|).

    Between the regions the flow is monotonic in Δp (the area only grows with Δp).
    """
    parameters = {"valve.leak_area": leak, "valve.crack_pressure": crack}
    parameters["valve.open_pressure"] = 2 * crack
    result = valve_rig.simulate(1.0, parameters=parameters, sample_rate=2000)
    dp = result["p"] - 1e6
    flow = result["flow"]
    k = 0.7 * math.sqrt(2 * 870.0)
    forward = dp >= 2 * crack
    reverse = dp <= -1e3
    assert forward.any() and reverse.any()
    np.testing.assert_allclose(flow[forward], k * 2e-5 * np.sqrt(dp[forward]), rtol=1e-9)
    np.testing.assert_allclose(flow[reverse], -k * leak * np.sqrt(-dp[reverse]), rtol=1e-9)
    order = np.argsort(dp)
    assert np.all(np.diff(flow[order]) >= -1e-15)
    assert np.max(-flow) < 1e-4 * np.max(flow)


# -- moving wall: force sign and volume guard ----------------------------------------------


def _moving_wall(values, target):
    chamber = MovingWallChamber("ch")
    content = chamber.content()
    numbers = {p.symbol: p.value for p in content.parameters}
    symbols = {s.name: s for e in content.equations for s in e.free_symbols}
    numbers.update({symbols[f"ch.{k}"]: v for k, v in values.items() if f"ch.{k}" in symbols})
    goal = symbols[f"ch.{target}"]
    for equation in content.equations:
        if goal in equation.free_symbols and not equation.has(der):
            residual = equation.subs({k: v for k, v in numbers.items() if k != goal})
            if residual.free_symbols == {goal}:
                offset = _floats(residual.subs(goal, 0))
                return -offset / (_floats(residual.subs(goal, 1)) - offset)
    raise KeyError(target)


@settings(max_examples=15, deadline=None)
@given(
    p=st.floats(1e4, 1e7),
    orientation=st.sampled_from([1.0, -1.0]),
    s=st.floats(-0.2, 0.2),
)
def test_moving_wall_pushes_outwards_and_guards_its_volume(p, orientation, s):
    """The force on the wall node, -flange.f, is (p - p_amb)·A towards larger volume.

    The volume is V0 + σ·A·(s - s0) while that exceeds V_min + w, never below V_min.
    """
    values = {"port.p": p, "orientation": orientation, "ambient_pressure": 1e5, "flange.s": s}
    on_wall = -_moving_wall(values, "flange.f")
    assert on_wall == pytest.approx(orientation * (p - 1e5) * 1e-3, rel=1e-12)
    volume = _moving_wall(values, "volume_now")
    geometric = 1e-5 + orientation * 1e-3 * s
    assert volume >= 1e-8 * (1 - 1e-12)
    if geometric >= 2e-8:
        assert volume == pytest.approx(geometric, rel=1e-12)


# -- a piston with band leakage between two moving-wall chambers ---------------------------


@pytest.fixture(scope="module")
def piston_rig(tmp_path_factory):
    """Bore (fixed) - seal - 1.5 kg piston; chamber a on its -s side, b on its +s side.

    Chamber a starts at 30 bar, b at 10 bar; a sine force shakes the piston.
    """
    assembly = {
        "components": {
            "bore": {"type": "fixed"},
            "a": {
                "type": "moving_wall_chamber",
                "parameters": {"volume": 1.3e-4, "orientation": 1.0},
                "start": {"port.p": {"start": 3e6, "fixed": True}},
            },
            "b": {
                "type": "moving_wall_chamber",
                "parameters": {"volume": 5.0e-4, "orientation": -1.0},
                "start": {"port.p": {"start": 1e6, "fixed": True}},
            },
            "seal": {"type": "seal_leakage", "parameters": {"gap": 3e-5}},
            "piston": {"type": "mass", "parameters": {"m": 1.5}},
            "push": {"type": "sine_force", "parameters": {"amplitude": 500.0, "frequency": 20.0}},
        },
        "connections": [
            ["bore.flange", "seal.flange_a"],
            ["a.port", "seal.a"],
            ["b.port", "seal.b"],
            ["a.flange", "b.flange", "seal.flange_b", "piston.flange", "push.flange"],
        ],
        "outputs": {"pa": "a.port.p", "pb": "b.port.p", "v": "piston.v"},
    }
    return acausal.load(
        write_assembly(tmp_path_factory.mktemp("oil"), "piston", assembly)
    ).compile()


def test_piston_with_band_leakage(piston_rig):
    """Oil mass is conserved, the seal sees the piston velocity, and its power is >= 0.

    The seal's flow and force along the simulated motion match the annular-gap formulas
    (written here), with v the piston velocity from the mass.
    """
    result = piston_rig.simulate(
        0.1,
        rtol=1e-9,
        sample_rate=5000,
        record=["a.volume_now", "b.volume_now", "seal.a.m_flow", "seal.flange_b.f", "seal.v"],
    )
    ratio = 1e-8
    mass = mixture_density(result["pa"], ratio) * result["a.volume_now"]
    mass = mass + mixture_density(result["pb"], ratio) * result["b.volume_now"]
    assert np.max(np.abs(mass - mass[0])) / mass[0] < 1e-7
    v, dp = result["v"], result["pa"] - result["pb"]
    assert np.max(np.abs(v)) > 1e-3
    np.testing.assert_allclose(result["seal.v"], v, rtol=1e-9, atol=1e-12)
    D, h, L, mu = 0.036, 3e-5, 0.01, 0.013
    q = math.pi * D * h**3 * dp / (12 * mu * L) - math.pi * D * h * v / 2
    f = mu * math.pi * D * L * v / h + math.pi * D * h * dp / 2
    np.testing.assert_allclose(result["seal.a.m_flow"], 870.0 * q, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(result["seal.flange_b.f"], f, rtol=1e-9, atol=1e-9)
    assert np.all(dp * q + f * v >= 0.0)
