"""Gas spring, friction and top mount: polytropic law, odd dissipative friction, exact multipliers.

Expected values come from formulas written here (numpy), not from the components.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy
from assembly_files import compile_in_new_folder
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import cumulative_simpson

from components.friction import Friction
from components.gas import GasSpring
from components.mounts import TopMount
from components.oil import emulsion_density


def _solve(component, values, target):
    """Evaluate the component's own equations at numbers and solve for ``target``.

    Parameters not in ``values`` take the component's defaults; the equation holding
    ``target`` is linear in it (force laws are explicit), so it is solved exactly.
    """
    content = component.content()
    path = component.path
    numbers = {p.symbol: p.value for p in content.parameters}
    symbols = {s.name: s for e in content.equations for s in e.free_symbols}
    numbers.update(
        {symbols[f"{path}.{k}"]: v for k, v in values.items() if f"{path}.{k}" in symbols}
    )
    goal = symbols[f"{path}.{target}"]
    for equation in content.equations:
        if goal in equation.free_symbols:
            residual = equation.subs({k: v for k, v in numbers.items() if k != goal})
            offset = float(residual.subs(goal, 0))
            slope = float(residual.subs(goal, 1)) - offset
            return -offset / slope
    raise KeyError(target)


# -- gas spring ----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def gas_rig(tmp_path_factory):
    """Oil at 30 ± 10 bar (2 Hz) feeds the gas spring through an orifice; piston free."""
    assembly = {
        "components": {
            "supply": {"type": "sine_pressure", "parameters": {"mean": 3e6, "frequency": 2.0}},
            "orifice": {"type": "orifice", "parameters": {"area": 2e-6}},
            "gas": {"type": "gas_spring"},
        },
        "connections": [["supply.port", "orifice.a"], ["orifice.b", "gas.port"]],
        "outputs": {"p": "gas.port.p", "s": "gas.flange.s"},
    }
    return compile_in_new_folder(tmp_path_factory, "gas", assembly)


@settings(max_examples=3, deadline=None)
@given(n=st.sampled_from([1.0, 1.4]), amplitude=st.sampled_from([5e5, 1e6]))
def test_gas_spring_is_polytropic_along_a_stroke(gas_rig, n, amplitude):
    """p·(V_g0 - A·s)^n = p_g0·V_g0^n over a stroke; oil pressure = gas pressure; mass balance.

    The oil that entered (∫ m_flow dt, Simpson) equals ρ(p)·A·s, the oil the space now
    holds, with ρ from the emulsion law: the piston's oil side conserves mass.
    """
    result = gas_rig.simulate(
        0.5,
        parameters={"gas.polytropic_exponent": n, "supply.amplitude": amplitude},
        rtol=1e-9,
        sample_rate=20000,
        record=["gas.gas_pressure", "gas.port.m_flow"],
    )
    p, s = result["p"], result["s"]
    volume = 1e-4 - 1e-3 * s
    invariant = p * volume**n / (3e6 * 1e-4**n)
    assert np.ptp(s) > 1e-3, "the piston must stroke"
    np.testing.assert_allclose(invariant, 1.0, rtol=1e-10)
    np.testing.assert_allclose(result["gas.gas_pressure"], p, rtol=1e-12)
    rho, _ = emulsion_density(sympy.Symbol("p"), 870.0, 1e5, 1.6e9, 1e-8, 296.8, 309.0)
    density = sympy.lambdify(sympy.Symbol("p"), rho, "numpy")(p)
    entered = cumulative_simpson(result["gas.port.m_flow"], x=result.time, initial=0.0)
    held = density * 1e-3 * s
    assert np.max(np.abs(entered - held)) < 1e-5 * np.max(np.abs(held))


@settings(max_examples=10, deadline=None)
@given(p=st.floats(1e5, 1e7), s=st.floats(-0.02, 0.02), n=st.sampled_from([1.0, 1.4]))
def test_floating_piston_force_and_gas_law(p, s, n):
    """-flange.f, the push on the node, is (p - p_g)·A: oil above gas pressure drives +s.

    p_g from the component at a piston position s equals p_g0·(V_g0/(V_g0 - A·s))^n.
    """
    gas = GasSpring("gas")
    values = {"port.p": p, "flange.s": s, "polytropic_exponent": n}
    p_gas = _solve(gas, values, "gas_pressure")
    assert p_gas == pytest.approx(3e6 * (1e-4 / (1e-4 - 1e-3 * s)) ** n, rel=1e-12)
    push = -_solve(gas, {**values, "gas_pressure": p_gas}, "flange.f")
    assert push == pytest.approx((p - p_gas) * 1e-3, rel=1e-9, abs=1e-9)


# -- friction ------------------------------------------------------------------------------

FRICTION = {"viscous": 50.0, "coulomb": 50.0, "static": 65.0, "stribeck_velocity": 5e-3}


def stribeck(v, viscous, coulomb, static, stribeck_velocity, width=1e-4):
    """The map with the regularised sign written out: 3/2ξ - ξ³/2 inside |v| < width."""
    v = np.asarray(v, dtype=float)
    xi = np.clip(v / width, -1.0, 1.0)
    sign = np.where(np.abs(v) < width, 1.5 * xi - 0.5 * xi**3, np.sign(v))
    level = coulomb + (static - coulomb) * np.exp(-((v / stribeck_velocity) ** 2))
    return viscous * v + level * sign


@settings(max_examples=30, deadline=None)
@given(
    v=st.one_of(st.floats(-2e-4, 2e-4), st.floats(-2.0, 2.0)),
    viscous=st.floats(0.0, 200.0),
    coulomb=st.floats(0.0, 150.0),
    ratio=st.floats(1.0, 1.5),
    stribeck_velocity=st.floats(1e-3, 1e-2),
)
def test_friction_is_odd_and_dissipative(v, viscous, coulomb, ratio, stribeck_velocity):
    """F(-v) = -F(v), F·v >= 0, F equals the written-out map; flange forces balance."""
    friction = Friction("fr")
    values = {
        "viscous": viscous,
        "coulomb": coulomb,
        "static": ratio * coulomb,
        "stribeck_velocity": stribeck_velocity,
        "velocity_width": 1e-4,
    }
    forward = _solve(friction, {**values, "v": v}, "flange_b.f")
    backward = _solve(friction, {**values, "v": -v}, "flange_b.f")
    assert backward == pytest.approx(-forward, rel=1e-12, abs=1e-12)
    assert forward * v >= 0.0
    expected = stribeck(v, viscous, coulomb, ratio * coulomb, stribeck_velocity)
    assert forward == pytest.approx(float(expected), rel=1e-10, abs=1e-12)
    assert _solve(friction, {**values, "v": v}, "flange_a.f") == pytest.approx(-forward)


@pytest.fixture(scope="module")
def friction_rig(tmp_path_factory):
    """A 1 kg slider on friction to the frame, pushed by 100 N at 2 Hz (stick-slip range)."""
    assembly = {
        "components": {
            "frame": {"type": "fixed"},
            "friction": {"type": "friction"},
            "body": {"type": "mass"},
            "push": {"type": "sine_force", "parameters": {"amplitude": 100.0, "frequency": 2.0}},
        },
        "connections": [
            ["frame.flange", "friction.flange_a"],
            ["friction.flange_b", "body.flange", "push.flange"],
        ],
        "outputs": {"v": "body.v", "force": "friction.flange_b.f"},
    }
    return compile_in_new_folder(tmp_path_factory, "friction", assembly)


def test_compiled_friction_follows_the_map(friction_rig):
    """In a simulated stick-slip motion the friction force is the map of the velocity, F·v >= 0."""
    result = friction_rig.simulate(1.0, rtol=1e-8, sample_rate=2000)
    v, force = result["v"], result["force"]
    assert np.max(np.abs(v)) > 1e-2
    np.testing.assert_allclose(force, stribeck(v, **FRICTION), rtol=1e-9, atol=1e-9)
    assert np.all(force * v >= -1e-12)


# -- top mount -----------------------------------------------------------------------------


def mount_reference(x, v, k1=1.0e6, k3=1.33e10, c=300.0):
    return k1 * x + k3 * x**3 + c * v


@settings(max_examples=25, deadline=None)
@given(
    x=st.floats(-8e-3, 8e-3),
    v=st.floats(-2.0, 2.0),
    s_f=st.floats(0.6, 1.4),
    s_x=st.floats(0.6, 1.4),
)
def test_mount_multipliers_scale_exactly(x, v, s_f, s_x):
    """F(x, v; s_F, s_x) = s_F·F_ref(x/s_x, v/s_x); F(s_x·x, s_x·v) = s_F·F(x, v) at unit scales."""
    mount = TopMount("mount")
    state = {"flange_a.s": 0.0, "flange_b.s": x, "v": v}
    scales = {"force_multiplier": s_f, "displacement_multiplier": s_x}
    scaled = _solve(mount, {**state, **scales}, "flange_b.f")
    assert scaled == pytest.approx(s_f * mount_reference(x / s_x, v / s_x), rel=1e-12, abs=1e-9)
    stretched = {"flange_a.s": 0.0, "flange_b.s": s_x * x, "v": s_x * v}
    unit = _solve(mount, state, "flange_b.f")
    again = _solve(mount, {**stretched, **scales}, "flange_b.f")
    assert again == pytest.approx(s_f * unit, rel=1e-12, abs=1e-9)
    assert _solve(mount, {**state, **scales}, "flange_a.f") == pytest.approx(-scaled)


@pytest.fixture(scope="module")
def mount_rig(tmp_path_factory):
    """A 1.5 kg rod mass on the mount under a steady 2 kN load, started in equilibrium."""
    assembly = {
        "components": {
            "frame": {"type": "fixed"},
            "mount": {"type": "top_mount"},
            "rod": {"type": "mass", "parameters": {"m": 1.5}},
            "load": {"type": "sine_force", "parameters": {"amplitude": 0.0, "offset": 2000.0}},
        },
        "connections": [
            ["frame.flange", "mount.flange_a"],
            ["mount.flange_b", "rod.flange", "load.flange"],
        ],
        "outputs": {"x": "rod.flange.s"},
        "initial": "steady_state",
    }
    return compile_in_new_folder(tmp_path_factory, "mount", assembly)


@settings(max_examples=4, deadline=None)
@given(s_f=st.sampled_from([0.6, 1.0, 1.4]), s_x=st.sampled_from([0.6, 1.3]))
def test_compiled_mount_deflection_scales(mount_rig, s_f, s_x):
    """Static deflection under F: x = s_x·ξ with k1·ξ + k3·ξ³ = F/s_F (root by bisection)."""
    result = mount_rig.simulate(
        0.01,
        parameters={"mount.force_multiplier": s_f, "mount.displacement_multiplier": s_x},
        sample_rate=1000,
    )
    low, high = 0.0, 1.0
    for _ in range(200):
        mid = (low + high) / 2
        low, high = (mid, high) if mount_reference(mid, 0.0) < 2000.0 / s_f else (low, mid)
    assert result["x"][0] == pytest.approx(s_x * low, rel=1e-9)
    assert math.isfinite(result["x"][-1])
