"""The Cartesian pendulum, an index-3 DAE: structure, invariants, period, initialisation.

::

    der(x) = vx          m der(vx) = -T x / L
    der(y) = vy          m der(vy) = -T y / L - m g          x^2 + y^2 = L^2

Index reduction differentiates the constraint twice; two states remain, and since
neither x nor y is a valid state over a whole swing the compiler generates both
selections (x, vx) and (y, vy) and the integrator switches between them. The
constraint is solved, not integrated, so it must hold to the Newton tolerance at
every sample however long the run.

Everything here is checked against mechanics, not against the library: the exact
period 4 sqrt(L/g) K(k^2), k = sin(theta0/2); the tension of a pendulum at rest,
m g cos(theta0); the tension along the swing, m (v^2 + g (-y)) / L (radial balance);
conservation of m v^2 / 2 + m g y.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st
from scipy.special import ellipk

import acausal

EXAMPLES = Path(__file__).resolve().parent.parent / "assemblies" / "examples"
EQUATIONS = [
    "der(x) = vx",
    "der(y) = vy",
    "m*der(vx) = -T*x/L",
    "m*der(vy) = -T*y/L - m*g",
    "x**2 + y**2 = L**2",
]
VELOCITIES = ["pendulum.vx", "pendulum.vy"]


def pendulum_assembly(**variables) -> dict:
    """The example's pendulum (L = 1, g = 9.81, m = 1) with other start values."""
    starts = {"x": 0.6, "y": -0.8, "vx": 0.0, "vy": 0.0, "T": 0.0}
    starts.update(variables)
    return {
        "description": "Cartesian pendulum with chosen start values",
        "components": {
            "pendulum": {
                "type": "equations",
                "parameters": {"L": 1.0, "g": 9.81, "m": 1.0},
                "variables": starts,
                "equations": EQUATIONS,
            }
        },
        "outputs": {"x": "pendulum.x", "y": "pendulum.y", "T": "pendulum.T"},
    }


def compile_dict(folder: Path, name: str, assembly: dict):
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(assembly, sort_keys=False))
    return acausal.load(path).compile()


@pytest.fixture(scope="module")
def example():
    return acausal.load(EXAMPLES / "pendulum.yaml").compile()


@pytest.fixture(scope="module")
def horizontal(tmp_path_factory):
    """Released horizontally at rest: x = L, y = 0, where x cannot be a state."""
    folder = tmp_path_factory.mktemp("pendulum")
    return compile_dict(folder, "horizontal", pendulum_assembly(x=1.0, y=0.0))


@pytest.fixture(scope="module")
def fixed_non_states(tmp_path_factory):
    """y and vy fixed, x and vx given as (inconsistent) guesses only."""
    folder = tmp_path_factory.mktemp("pendulum")
    assembly = pendulum_assembly(
        x=0.3, y={"start": -0.8, "fixed": True}, vy={"start": 0.5, "fixed": True}
    )
    return compile_dict(folder, "fixed_non_states", assembly)


def relative_constraint_error(result, length):
    return np.max(np.abs(result["x"] ** 2 + result["y"] ** 2 - length**2)) / length**2


def zero_crossings(t, signal):
    """Times where ``signal`` changes sign, by linear interpolation between samples."""
    k = np.nonzero(np.sign(signal[:-1]) * np.sign(signal[1:]) < 0)[0]
    return t[k] - signal[k] * (t[k + 1] - t[k]) / (signal[k + 1] - signal[k])


def exact_period(length, gravity, theta0):
    return 4 * np.sqrt(length / gravity) * ellipk(np.sin(theta0 / 2) ** 2)


def test_example_is_index_3_with_two_states(example):
    """``acausal check`` reports index 3, 5 equations and unknowns, and 2 states per mode.

    Each mode integrates one position and its velocity: (x, vx) or (y, vy).
    """
    report = example.check_report()
    assert report["index"] == 3
    assert report["equations"] == report["unknowns"] == 5
    assert report["states"] == 2
    assert report["dynamic_state_selection"]
    selections = {frozenset(states) for states in report["modes"]}
    assert {
        frozenset({"pendulum.x", "pendulum.vx"}),
        frozenset({"pendulum.y", "pendulum.vy"}),
    } <= selections
    assert all(len(states) == 2 for states in report["modes"])


def test_example_ten_seconds(example):
    """A 10 s run of the example keeps the constraint, the period and the tension right.

    * x^2 + y^2 = L^2 to 1e-6 relative at every sample;
    * the period from the zero crossings of x equals 4 sqrt(L/g) K(sin^2(theta0/2))
      (theta0 = acos(0.8) from the start values) to 0.1 %;
    * the tension obeys the radial balance T = m (vx^2 + vy^2 - g y) / L at every
      sample, so the algebraic variable follows the states rather than drifting.
    """
    result = example.simulate(10.0, sample_rate=1000.0, record=VELOCITIES)
    length, gravity, mass = 1.0, 9.81, 1.0
    assert relative_constraint_error(result, length) <= 1e-6
    crossings = zero_crossings(result.time, result["x"])
    assert len(crossings) >= 10  # about 2 s per period, two crossings each
    period = 2 * (crossings[-1] - crossings[0]) / (len(crossings) - 1)
    assert period == pytest.approx(exact_period(length, gravity, np.arccos(0.8)), rel=1e-3)
    speed2 = result["pendulum.vx"] ** 2 + result["pendulum.vy"] ** 2
    radial = mass * (speed2 - gravity * result["y"]) / length
    np.testing.assert_allclose(result["T"], radial, rtol=0, atol=1e-6 * mass * gravity)


@given(length=st.floats(0.8, 3.0), gravity=st.floats(1.0, 25.0), mass=st.floats(0.1, 10.0))
def test_period_and_initial_tension_for_other_parameters(example, length, gravity, mass):
    """Changing L, g and m by ``parameters=`` moves period and tension as mechanics says.

    The start value x = 0.6 is the state; y = -sqrt(L^2 - 0.36) follows from the
    constraint (its start value, -0.8, is only the Newton guess), so theta0 =
    acos(sqrt(L^2 - 0.36) / L). At t = 0 the pendulum is at rest and T must be the
    consistent value m g cos(theta0), not its start value 0; the initialisation report
    must say that T was changed.
    """
    cos0 = np.sqrt(length**2 - 0.36) / length
    period = exact_period(length, gravity, np.arccos(cos0))
    parameters = {"pendulum.L": length, "pendulum.g": gravity, "pendulum.m": mass}
    result = example.simulate(3.2 * period, parameters=parameters, sample_rate=2000.0 / period)
    assert relative_constraint_error(result, length) <= 1e-6
    assert result["x"][0] == 0.6
    assert result["y"][0] == pytest.approx(-length * cos0, rel=1e-12)
    assert result["T"][0] == pytest.approx(mass * gravity * cos0, rel=1e-9)
    changed = {entry["variable"]: entry for entry in result.initial["changed"]}
    assert changed["pendulum.T"]["start"] == 0.0
    assert changed["pendulum.T"]["value"] == pytest.approx(mass * gravity * cos0, rel=1e-9)
    crossings = zero_crossings(result.time, result["x"])
    assert len(crossings) >= 6
    measured = 2 * (crossings[-1] - crossings[0]) / (len(crossings) - 1)
    assert measured == pytest.approx(period, rel=1e-3)


def test_initial_tension_in_check_report(example):
    """``acausal check --json`` reports the consistent T(0) = m g cos(theta0) = 7.848 N."""
    initial = example.check_report()["initial"]
    freed = {entry["variable"]: entry for entry in initial["freed"]}
    assert freed["pendulum.T"]["value"] == pytest.approx(9.81 * 0.8, rel=1e-12)
    assert freed["pendulum.T"]["start"] == 0.0


HORIZONTAL_RUN = 100.0


def test_horizontal_release(horizontal):
    """Released horizontally, the pendulum swings through the bottom to the other side.

    At x = L the pivot of solving y from the constraint vanishes, so the run must start
    in the (y, vy) selection and switch selections on every swing (mode_switches > 0).
    Over 100 s (about 42 periods): x passes through 0 and reaches |x| = L on both sides
    (to 1e-6), the constraint holds to 1e-6 relative, and the energy
    m v^2 / 2 + m g y stays within 1e-4 m g L of its start value at rtol = 1e-8. The
    drift at rtol = 1e-6 is at least ten times larger: it is discretisation error of
    the integrator that shrinks with the tolerance, not a kick at each mode switch.
    """
    report = horizontal.check_report()
    assert set(report["initial"]["states"]) == {"pendulum.y", "pendulum.vy"}

    def run(rtol):
        result = horizontal.simulate(
            HORIZONTAL_RUN, sample_rate=200.0, rtol=rtol, record=VELOCITIES
        )
        speed2 = result["pendulum.vx"] ** 2 + result["pendulum.vy"] ** 2
        energy = 0.5 * speed2 + 9.81 * result["y"]
        return result, np.max(np.abs(energy - energy[0]))

    result, drift = run(1e-8)
    x = result["x"]
    assert result.statistics["mode_switches"] > 0
    assert relative_constraint_error(result, 1.0) <= 1e-6
    assert len(zero_crossings(result.time, x)) >= 80
    assert np.min(x) <= -1.0 + 1e-6
    late = result.time > HORIZONTAL_RUN / 2
    assert np.max(x[late]) >= 1.0 - 1e-6 and np.min(x[late]) <= -1.0 + 1e-6
    assert drift <= 1e-4 * 9.81
    _, coarse_drift = run(1e-6)
    assert coarse_drift >= 10 * drift


def test_fixed_start_values_of_non_states_are_honoured(fixed_non_states):
    """``fixed: true`` on y and vy, which are not states, is met by moving the states.

    The states are (x, vx) (x's start 0.3 is far from consistent with y = -0.8): the
    initialisation must free them and solve x = 0.6 from the constraint and
    vx = -y vy / x = 2/3 from its derivative, and report it. The tension follows:
    T = m (v^2 - g y) / L with v^2 = vx^2 + vy^2.
    """
    result = fixed_non_states.simulate(1.0, sample_rate=1000.0, record=VELOCITIES)
    initial = result.initial
    assert set(initial["states"]) == {"pendulum.x", "pendulum.vx"}
    assert result["y"][0] == pytest.approx(-0.8, rel=1e-9)
    assert result["pendulum.vy"][0] == pytest.approx(0.5, rel=1e-9)
    assert result["x"][0] == pytest.approx(0.6, rel=1e-9)
    vx = 0.8 * 0.5 / 0.6
    assert result["pendulum.vx"][0] == pytest.approx(vx, rel=1e-9)
    assert result["T"][0] == pytest.approx((vx**2 + 0.25) + 9.81 * 0.8, rel=1e-9)
    fixed = {entry["variable"] for entry in initial["fixed"]}
    assert {"pendulum.y", "pendulum.vy"} <= fixed
    freed = {entry["variable"]: entry["reason"] for entry in initial["freed"]}
    assert freed["pendulum.x"] == freed["pendulum.vx"] == "freed to meet a fixed start value"
    assert relative_constraint_error(result, 1.0) <= 1e-6
