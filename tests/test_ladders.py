"""Linear ladders against the exact solution of their linear state-space model.

Two families of exactly linear assemblies, driven by an input given as samples:

* mass-spring-damper chains ``frame - spring||damper - mass - spring||damper - mass ...``
  with a force input on the last mass, N in {1, 2, 4};
* hydraulic RC ladders ``pressure_source - restriction - chamber - restriction - chamber ...``
  whose chambers are ``type: equations`` components with the LINEAR compressibility law
  ``V*rho0/beta*der(port.p) = port.m_flow``, N in {1, 3, 5}.

The reference is independent of the compiler: the state-space matrices are written
down by hand from the component laws, and the response to the input is computed
exactly. ``CompiledModel.input_tables`` documents that sampled inputs become the
not-a-knot cubic spline through the samples (scipy's ``CubicSpline`` default), so the
input is a cubic polynomial on each sample interval; with the input's derivatives
appended to the state as a chain of integrators (Van Loan's construction), one
matrix exponential propagates the exact solution from output sample to output sample.
The only error left is the integrator's, and the tolerances below are stated in
multiples of ``rtol``.

Sizes come from small fixed sets so that the compile cache serves the repeats;
parameters vary through ``parameters=`` at simulate time.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
import yaml
from hypothesis import given
from hypothesis import strategies as st
from scipy.interpolate import CubicSpline

import acausal

#: Relative tolerance handed to the integrator.
RTOL = 1e-8
#: Allowed global error, in multiples of RTOL, relative to the peak of the response. Error
#: control is local (per step, at RTOL); over the few hundred steps of these runs the
#: global error of a damped linear system stays within a small multiple of it (about
#: 5 x RTOL is observed); 100 x leaves room without letting a wrong model through (a
#: wrong input interpolation or sign gives errors of order 1e-3 to 1).
GLOBAL_ERROR_FACTOR = 100.0

CHAIN_SIZES = (1, 2, 4)
LADDER_SIZES = (1, 3, 5)


# -- the exact reference ---------------------------------------------------------------


def exact_response(a, b, x0, sample_times, samples, output_times):
    """Exact solution of ``x' = a x + b u`` with ``u`` the not-a-knot spline of the samples.

    ``output_times`` must be uniform and contain every sample time, so that each
    output step lies inside one cubic piece of the spline.
    """
    spline = CubicSpline(sample_times, samples, bc_type="not-a-knot")
    n = a.shape[0]
    step = output_times[1] - output_times[0]
    augmented = np.zeros((n + 4, n + 4))
    augmented[:n, :n] = a
    augmented[:n, n] = b
    augmented[n:, n:] = np.diag(np.ones(3), 1)  # (u, u', u'', u''') is a chain of integrators
    propagator = scipy.linalg.expm(augmented * step)
    x = np.array(x0, dtype=float)
    out = np.empty((len(output_times), n))
    out[0] = x
    for k, start in enumerate(output_times[:-1]):
        piece = min(np.searchsorted(spline.x, start + step / 2) - 1, len(spline.x) - 2)
        d = start - spline.x[piece]
        c3, c2, c1, c0 = spline.c[:, piece]
        jet = [
            c0 + d * (c1 + d * (c2 + d * c3)),
            c1 + d * (2 * c2 + 3 * d * c3),
            2 * c2 + 6 * d * c3,
            6 * c3,
        ]
        x = (propagator @ np.concatenate([x, jet]))[:n]
        out[k + 1] = x
    return out


def test_exact_response_of_a_first_order_lag():
    """The reference itself: x' = -x/tau + u/tau with u = t (linear samples) has a closed form.

    x(t) = t - tau (1 - exp(-t/tau)) from x(0) = 0; the not-a-knot spline of samples of
    a straight line is that line, so the reference must reproduce it to rounding.
    """
    tau = 0.3
    sample_times = np.linspace(0.0, 2.0, 21)
    output_times = np.linspace(0.0, 2.0, 201)
    x = exact_response(
        np.array([[-1 / tau]]), np.array([1 / tau]), [0.0], sample_times, sample_times, output_times
    )
    expected = output_times - tau * (1 - np.exp(-output_times / tau))
    np.testing.assert_allclose(x[:, 0], expected, rtol=0, atol=1e-13)


# -- assemblies ------------------------------------------------------------------------


def chain_assembly(n: int) -> dict:
    """frame - (spring1 || damper1) - mass1 - ... - massN <- force input."""
    components = {"frame": {"type": "fixed"}, "push": {"type": "force_source"}}
    connections = []
    previous = "frame.flange"
    outputs = {}
    for i in range(1, n + 1):
        components[f"spring{i}"] = {"type": "spring"}
        components[f"damper{i}"] = {"type": "damper"}
        components[f"mass{i}"] = {"type": "mass"}
        connections.append([previous, f"spring{i}.flange_a", f"damper{i}.flange_a"])
        connections.append([f"spring{i}.flange_b", f"damper{i}.flange_b", f"mass{i}.flange"])
        previous = f"mass{i}.flange"
        outputs[f"s{i}"] = f"mass{i}.flange.s"
    connections.append([previous, "push.flange"])
    return {
        "description": f"{n}-mass spring-damper chain driven by a force",
        "components": components,
        "connections": connections,
        "inputs": {"force": {"to": "push.force", "default": 0.0}},
        "outputs": outputs,
    }


LINEAR_CHAMBER = {
    "type": "equations",
    "parameters": {"V": 1.0e-5, "rho0": 870.0, "beta": 1.5e9},
    "variables": {"p": 1.0e5},
    "ports": {"port": "hydraulic"},
    "equations": ["V*rho0/beta*der(port.p) = port.m_flow", "p = port.p"],
}
INITIAL_PRESSURE = 1.0e5


def ladder_assembly(n: int) -> dict:
    """pressure_source - r1 - chamber1 - r2 - chamber2 - ... - chamberN (dead end)."""
    components = {"source": {"type": "pressure_source"}}
    connections = []
    previous = "source.port"
    outputs = {}
    for i in range(1, n + 1):
        components[f"r{i}"] = {"type": "laminar_restriction"}
        components[f"chamber{i}"] = dict(LINEAR_CHAMBER)
        connections.append([previous, f"r{i}.a"])
        connections.append([f"r{i}.b", f"chamber{i}.port"])
        previous = f"chamber{i}.port"
        outputs[f"p{i}"] = f"chamber{i}.p"
    return {
        "description": f"{n}-chamber linear RC ladder fed by a pressure source",
        "components": components,
        "connections": connections,
        "inputs": {"pressure": {"to": "source.pressure", "default": INITIAL_PRESSURE}},
        "outputs": outputs,
    }


@pytest.fixture(scope="module")
def compiled(tmp_path_factory):
    """``compiled(kind, n)``: the compiled chain or ladder, compiled once per size."""
    folder = tmp_path_factory.mktemp("ladders")
    models = {}

    def get(kind: str, n: int):
        if (kind, n) not in models:
            build = chain_assembly if kind == "chain" else ladder_assembly
            path = folder / f"{kind}{n}.yaml"
            path.write_text(yaml.safe_dump(build(n), sort_keys=False))
            models[kind, n] = acausal.load(path).compile()
        return models[kind, n]

    return get


# -- state-space models written from the component laws --------------------------------


def chain_state_space(m, c, d):
    """States (s_1..s_N, v_1..v_N); spring/damper i joins node i-1 (frame: node 0) to node i.

    m_i v_i' = -c_i (s_i - s_{i-1}) - d_i (v_i - v_{i-1}) + c_{i+1} (s_{i+1} - s_i)
    + d_{i+1} (v_{i+1} - v_i) [+ F on the last mass].
    """
    n = len(m)
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    for i in range(n):
        # element i (spring i, damper i) joins node i - 1 (the frame for i = 0) and node i
        a[n + i, i] -= c[i] / m[i]
        a[n + i, n + i] -= d[i] / m[i]
        if i > 0:
            a[n + i, i - 1] += c[i] / m[i]
            a[n + i, n + i - 1] += d[i] / m[i]
        if i + 1 < n:  # element i + 1 joins node i and node i + 1
            a[n + i, i + 1] += c[i + 1] / m[i]
            a[n + i, i] -= c[i + 1] / m[i]
            a[n + i, n + i + 1] += d[i + 1] / m[i]
            a[n + i, n + i] -= d[i + 1] / m[i]
    b = np.zeros(2 * n)
    b[2 * n - 1] = 1.0 / m[-1]
    return a, b


def ladder_state_space(capacitance, conductance):
    """States p_1..p_N; C_i p_i' = G_i (p_{i-1} - p_i) - G_{i+1} (p_i - p_{i+1}), p_0 = input."""
    n = len(capacitance)
    a = np.zeros((n, n))
    for i in range(n):
        a[i, i] -= conductance[i] / capacitance[i]
        if i > 0:
            a[i, i - 1] += conductance[i] / capacitance[i]
        if i + 1 < n:
            a[i, i + 1] += conductance[i + 1] / capacitance[i]
            a[i, i] -= conductance[i + 1] / capacitance[i]
    b = np.zeros(n)
    b[0] = conductance[0] / capacitance[0]
    return a, b


def test_chain_state_space_of_one_mass():
    """The hand-written chain matrices for N = 1 are the textbook m s'' + d s' + c s = F."""
    a, b = chain_state_space([2.0], [50.0], [3.0])
    np.testing.assert_array_equal(a, [[0.0, 1.0], [-25.0, -1.5]])
    np.testing.assert_array_equal(b, [0.0, 0.5])


# -- the properties --------------------------------------------------------------------

CHAIN_STOP = 2.0
CHAIN_SAMPLE_TIMES = np.linspace(0.0, CHAIN_STOP, 41)  # every 0.05 s, on the output grid
CHAIN_RATE = 200.0


@st.composite
def chain_cases(draw):
    n = draw(st.sampled_from(CHAIN_SIZES))
    values = st.floats
    m = draw(st.lists(values(0.5, 5.0), min_size=n, max_size=n))
    c = draw(st.lists(values(1.0e2, 1.0e4), min_size=n, max_size=n))
    d = draw(st.lists(values(0.5, 50.0), min_size=n, max_size=n))
    # A drawn sequence of samples on top of a fixed sine, so that no draw leaves the chain at rest.
    noise = draw(
        st.lists(
            values(-50.0, 50.0), min_size=CHAIN_SAMPLE_TIMES.size, max_size=CHAIN_SAMPLE_TIMES.size
        )
    )
    force = 50.0 * np.sin(2 * np.pi * CHAIN_SAMPLE_TIMES) + np.array(noise)
    return n, np.array(m), np.array(c), np.array(d), force


@given(case=chain_cases())
def test_mass_spring_damper_chain_matches_state_space(compiled, case):
    """Every mass position of an N-mass chain equals the exact linear response.

    Proves that flattening (node equations, the sign convention of flange forces),
    alias elimination, index reduction of the fixed frame, the generated code and the
    integrator together solve m_i s_i'' = (spring and damper tensions) + F exactly as
    the linear ODE does, for random masses, stiffnesses, dampings and a random sampled
    force (read through the documented not-a-knot spline, checked on the recorded
    source force), within 100 x rtol of the peak.
    """
    n, m, c, d, force = case
    model = compiled("chain", n)
    parameters = {}
    for i in range(n):
        parameters[f"mass{i + 1}.m"] = m[i]
        parameters[f"spring{i + 1}.c"] = c[i]
        parameters[f"damper{i + 1}.d"] = d[i]
    result = model.simulate(
        CHAIN_STOP,
        parameters=parameters,
        inputs={"force": (CHAIN_SAMPLE_TIMES, force)},
        sample_rate=CHAIN_RATE,
        rtol=RTOL,
        record=["push.flange.f"],
    )
    # The force source applies the documented spline of the samples (flange.f = -force).
    applied = CubicSpline(CHAIN_SAMPLE_TIMES, force, bc_type="not-a-knot")(result.time)
    np.testing.assert_allclose(
        result["push.flange.f"], -applied, rtol=0, atol=1e-12 * np.max(np.abs(force))
    )
    a, b = chain_state_space(m, c, d)
    reference = exact_response(a, b, np.zeros(2 * n), CHAIN_SAMPLE_TIMES, force, result.time)
    peak = np.max(np.abs(reference[:, :n]))
    assert peak > 1e-4, "the force must move the chain for the comparison to mean anything"
    for i in range(n):
        error = np.max(np.abs(result[f"s{i + 1}"] - reference[:, i]))
        assert error <= GLOBAL_ERROR_FACTOR * RTOL * peak, (
            f"mass{i + 1}: position error {error:.3g} m against a peak of {peak:.3g} m"
        )


LADDER_STOP = 1.0
LADDER_SAMPLE_TIMES = np.linspace(0.0, LADDER_STOP, 21)  # every 0.05 s, on the output grid
LADDER_RATE = 200.0


@st.composite
def ladder_cases(draw):
    n = draw(st.sampled_from(LADDER_SIZES))
    volume = draw(st.lists(st.floats(1.0e-5, 1.0e-4), min_size=n, max_size=n))
    conductance = draw(st.lists(st.floats(1.0e-10, 1.0e-9), min_size=n, max_size=n))
    pressure = draw(
        st.lists(
            st.floats(1.0e6, 5.0e6),
            min_size=LADDER_SAMPLE_TIMES.size,
            max_size=LADDER_SAMPLE_TIMES.size,
        )
    )
    return n, np.array(volume), np.array(conductance), np.array(pressure)


@given(case=ladder_cases())
def test_hydraulic_rc_ladder_matches_state_space(compiled, case):
    """Every chamber pressure of an N-chamber laminar ladder equals the exact linear response.

    Chambers are text components with C = V rho0 / beta; restrictions carry
    G (p_a - p_b); the source imposes the sampled pressure. Proves that hydraulic nodes
    conserve mass flow with the right signs, that the text-equation chamber and the
    library restriction compose into C_i p_i' = sum of inflows, and that the chambers
    start at their start value (1e5 Pa) while the source jumps to megapascals, within
    100 x rtol of the peak pressure (time constants C/G from 6 ms to 0.6 s). The
    recorded source pressure is the spline of the samples, and the recorded flows
    obey the restriction law with the documented sign (flow INTO the component).
    """
    n, volume, conductance, pressure = case
    model = compiled("ladder", n)
    parameters = {}
    for i in range(n):
        parameters[f"chamber{i + 1}.V"] = volume[i]
        parameters[f"r{i + 1}.conductance"] = conductance[i]
    result = model.simulate(
        LADDER_STOP,
        parameters=parameters,
        inputs={"pressure": (LADDER_SAMPLE_TIMES, pressure)},
        sample_rate=LADDER_RATE,
        rtol=RTOL,
        record=["source.port.p"] + [f"r{i}.b.m_flow" for i in range(1, n + 1)],
    )
    source = CubicSpline(LADDER_SAMPLE_TIMES, pressure, bc_type="not-a-knot")(result.time)
    np.testing.assert_allclose(result["source.port.p"], source, rtol=1e-12)
    # Mass flow INTO each restriction at b is -G (p_upstream - p_downstream), exactly.
    upstream = result["source.port.p"]
    for i in range(1, n + 1):
        downstream = result[f"p{i}"]
        flow = conductance[i - 1] * (upstream - downstream)
        np.testing.assert_allclose(
            result[f"r{i}.b.m_flow"], -flow, rtol=1e-9, atol=1e-12 * np.max(np.abs(flow))
        )
        upstream = downstream
    rho0, beta = LINEAR_CHAMBER["parameters"]["rho0"], LINEAR_CHAMBER["parameters"]["beta"]
    a, b = ladder_state_space(volume * rho0 / beta, conductance)
    start = np.full(n, INITIAL_PRESSURE)
    reference = exact_response(a, b, start, LADDER_SAMPLE_TIMES, pressure, result.time)
    peak = np.max(np.abs(reference))
    for i in range(n):
        simulated = result[f"p{i + 1}"]
        assert simulated[0] == pytest.approx(INITIAL_PRESSURE, rel=1e-12)
        error = np.max(np.abs(simulated - reference[:, i]))
        assert error <= GLOBAL_ERROR_FACTOR * RTOL * peak, (
            f"chamber{i + 1}: pressure error {error:.3g} Pa against a peak of {peak:.3g} Pa"
        )
