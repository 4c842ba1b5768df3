"""Translational mechanics end to end: rigidly joined masses and a dissipative chain.

* ``assemblies/examples/two_masses.yaml``: two masses on one node pushed by a sine
  force. Joining them rigidly makes the system index 3 (s1 = s2 differentiated twice);
  after index reduction one position and one velocity remain, and the motion is that
  of one body of mass m1 + m2, which integrates analytically.
* A spring-damper-mass chain released from a strained state with no forcing is a
  passive system: its stored energy (kinetic plus spring) can only decrease, and what
  it loses is exactly what the dampers dissipate.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import cumulative_simpson

import acausal
import acausal.compile.build

EXAMPLES = Path(__file__).resolve().parent.parent / "assemblies" / "examples"

RTOL = 1e-8
#: Global error allowed, in multiples of RTOL relative to the peak of the signal (error
#: control is per step; the accumulated error observed is a few x RTOL).
GLOBAL_ERROR_FACTOR = 100.0
#: Absolute tolerance (m, m/s) passed to the integrator where a signal may be small, so
#: that the error bound stays relative (the default, rtol x nominal, is 1e-8 m/s).
ATOL = 1e-12


@pytest.fixture(scope="module")
def two_masses():
    return acausal.load(EXAMPLES / "two_masses.yaml").compile()


def test_two_masses_structure(two_masses):
    """The rigid joint is found: index 3, two states (one position, one velocity), one mode.

    The pivots of the constraint s1 = s2 are constant, so a single static selection
    is exact; dynamic state selection must not be switched on for it.
    """
    report = two_masses.check_report()
    assert report["index"] == 3
    assert report["states"] == 2
    assert len(report["modes"]) == 1
    assert not report["dynamic_state_selection"]
    (states,) = report["modes"]
    assert sum(name.endswith(".v") for name in states) == 1, states
    assert sum(name.endswith(".s") for name in states) == 1, states
    assert report["initial"]["changed"] == []


def rigid_body_motion(t, total_mass, amplitude, frequency):
    """Position and velocity from rest at 0 under F = amplitude sin(w t): M v' = F."""
    w = 2 * np.pi * frequency
    velocity = amplitude / (total_mass * w) * (1 - np.cos(w * t))
    position = amplitude / (total_mass * w) * (t - np.sin(w * t) / w)
    return position, velocity


@given(
    m1=st.floats(0.1, 10.0),
    m2=st.floats(0.1, 10.0),
    amplitude=st.floats(0.1, 10.0),
    frequency=st.floats(0.1, 5.0),
)
def test_two_masses_move_as_one_body(two_masses, m1, m2, amplitude, frequency):
    """Position and velocity of the common node follow F = (m1 + m2) a exactly.

    Parameters change through ``parameters=`` on the one compiled model. Also checks the
    force the node passes to m2, m2/(m1 + m2) F, which is an output computed from the
    index-reduced equations (the second derivative of the constraint).
    """
    parameters = {"m1.m": m1, "m2.m": m2, "push.amplitude": amplitude, "push.frequency": frequency}
    result = two_masses.simulate(
        3.0, parameters=parameters, rtol=RTOL, atol=ATOL, sample_rate=100.0
    )
    position, velocity = rigid_body_motion(result.time, m1 + m2, amplitude, frequency)
    force = amplitude * np.sin(2 * np.pi * frequency * result.time)
    for name, expected in (("position", position), ("velocity", velocity)):
        error = np.max(np.abs(result[name] - expected))
        peak = np.max(np.abs(expected))
        allowed = GLOBAL_ERROR_FACTOR * (RTOL * peak + ATOL)
        assert error <= allowed, f"{name}: error {error:.3g}, peak {peak:.3g}"
    np.testing.assert_allclose(
        result["force_on_m2"], m2 / (m1 + m2) * force, rtol=0, atol=1e-9 * amplitude
    )


def test_parameter_changes_do_not_recompile(two_masses, monkeypatch):
    """``parameters=`` changes the physics without compiling; reloading hits the cache.

    ``build_model`` (the cold path of the compiler) is replaced by a counter: loading
    the same file again must come from the cache and no simulation may call it. The
    parameter change must take effect: doubling both masses halves the velocity.
    """
    calls = []
    original = acausal.compile.build.build_model

    def counting(*args, **kwargs):
        calls.append(args)
        return original(*args, **kwargs)

    monkeypatch.setattr(acausal.compile.build, "build_model", counting)
    again = acausal.load(EXAMPLES / "two_masses.yaml").compile()
    assert again.from_cache
    assert again.metadata["key"] == two_masses.metadata["key"]
    light = again.simulate(2.0, rtol=RTOL)
    heavy = again.simulate(2.0, parameters={"m1.m": 2.0, "m2.m": 6.0}, rtol=RTOL)
    assert calls == []
    peak = np.max(np.abs(light["velocity"]))
    np.testing.assert_allclose(
        heavy["velocity"], light["velocity"] / 2, rtol=0, atol=GLOBAL_ERROR_FACTOR * RTOL * peak
    )
    # The defaults are untouched by a run with overrides.
    default_again = again.simulate(2.0, rtol=RTOL)
    np.testing.assert_array_equal(default_again["velocity"], light["velocity"])


# -- passivity -------------------------------------------------------------------------

CHAIN_START = (0.05, 0.15, 0.10)  # m; springs 1 and 2 stretched, spring 3 compressed


def passive_chain(starts) -> dict:
    """frame - (spring1 || damper1) - mass1 - ... - mass3, free end, no forcing."""
    components = {"frame": {"type": "fixed"}}
    connections = []
    previous = "frame.flange"
    outputs = {}
    for i, start in enumerate(starts, start=1):
        components[f"spring{i}"] = {"type": "spring"}
        components[f"damper{i}"] = {"type": "damper"}
        components[f"mass{i}"] = {"type": "mass", "start": {"flange.s": start}}
        connections.append([previous, f"spring{i}.flange_a", f"damper{i}.flange_a"])
        connections.append([f"spring{i}.flange_b", f"damper{i}.flange_b", f"mass{i}.flange"])
        previous = f"mass{i}.flange"
        outputs[f"s{i}"] = f"mass{i}.flange.s"
    return {
        "description": "passive chain released from a strained state",
        "components": components,
        "connections": connections,
        "outputs": outputs,
    }


@pytest.fixture(scope="module")
def chain(tmp_path_factory):
    path = tmp_path_factory.mktemp("mechanics") / "passive_chain.yaml"
    path.write_text(yaml.safe_dump(passive_chain(CHAIN_START), sort_keys=False))
    return acausal.load(path).compile()


N = len(CHAIN_START)


@given(
    m=st.lists(st.floats(0.5, 5.0), min_size=N, max_size=N),
    c=st.lists(st.floats(1.0e2, 1.0e4), min_size=N, max_size=N),
    d=st.lists(st.floats(0.1, 20.0), min_size=N, max_size=N),
)
def test_passive_chain_loses_energy_monotonically(chain, m, c, d):
    """Stored energy never increases and its loss equals the damper dissipation.

    E = sum 1/2 m_i v_i^2 + sum 1/2 c_i (s_i - s_(i-1))^2 with the frame at 0 and the
    springs' rest length 0; dE/dt = -sum d_i (v_i - v_(i-1))^2 <= 0. Velocities are
    recorded with ``record=``. Proves the sign conventions make springs and dampers
    store and dissipate rather than create energy, that the start positions are used as
    initial conditions, and (by the balance E(t) + dissipated(t) = E(0), integrated by
    Simpson's rule at 5 kHz) that no energy leaks anywhere else. The recorded element
    forces (alias-eliminated port variables) carry the documented signs.
    """
    velocities = [f"mass{i}.v" for i in range(1, N + 1)]
    tensions = [f"spring{i}.flange_a.f" for i in range(1, N + 1)]
    damping = [f"damper{i}.flange_b.f" for i in range(1, N + 1)]
    parameters = {}
    for i in range(N):
        parameters[f"mass{i + 1}.m"] = m[i]
        parameters[f"spring{i + 1}.c"] = c[i]
        parameters[f"damper{i + 1}.d"] = d[i]
    result = chain.simulate(
        2.0,
        parameters=parameters,
        rtol=RTOL,
        sample_rate=5000.0,
        record=velocities + tensions + damping,
    )
    zero = np.zeros_like(result.time)
    s = [zero] + [result[f"s{i}"] for i in range(1, N + 1)]
    v = [zero] + [result[name] for name in velocities]
    for i in range(N):
        assert s[i + 1][0] == pytest.approx(CHAIN_START[i], rel=1e-12)
        assert v[i + 1][0] == 0.0
    for i in range(N):
        # Forces on the elements at their ends, recovered from the eliminated aliases:
        # flange_a.f = -c (s_b - s_a), flange_b.f = d (v_b - v_a).
        spring = -c[i] * (s[i + 1] - s[i])
        np.testing.assert_allclose(result[tensions[i]], spring, rtol=1e-9, atol=1e-12 * c[i])
        damper = d[i] * (v[i + 1] - v[i])
        np.testing.assert_allclose(result[damping[i]], damper, rtol=1e-9, atol=1e-12 * d[i])
    energy = sum(0.5 * m[i] * v[i + 1] ** 2 + 0.5 * c[i] * (s[i + 1] - s[i]) ** 2 for i in range(N))
    power = sum(d[i] * (v[i + 1] - v[i]) ** 2 for i in range(N))
    initial = energy[0]
    # Where every relative velocity vanishes dE/dt = 0 and E may wiggle by the
    # integration error: allow 10 x rtol of the initial energy per sample.
    rises = np.diff(energy)
    assert np.max(rises) <= 10 * RTOL * initial, (
        f"energy rose by {np.max(rises):.3g} J of {initial:.3g} J"
    )
    assert energy[-1] < initial * (1 - 1e-3), "the dampers must dissipate a measurable share"
    dissipated = cumulative_simpson(power, x=result.time, initial=0.0)
    balance = np.max(np.abs(energy + dissipated - initial))
    assert balance <= 1e-4 * initial, f"energy balance off by {balance:.3g} J of {initial:.3g} J"
