"""The component API beyond the basics: derived parameters, in-process registration, input derivatives."""

from __future__ import annotations

import numpy as np
import pytest
from assembly_files import write_assembly

import acausal
from acausal import Component, DerivedParameter, Parameter, Port, Variable, der
from acausal.model import registry
from acausal.model.domains import TRANSLATIONAL


def coil_stiffness(shear_modulus, wire_diameter, coil_diameter, active_coils):
    """Helical spring rate G·d⁴ / (8·D³·n) [N/m], as a plain Python helper."""
    return shear_modulus * wire_diameter**4 / (8.0 * coil_diameter**3 * active_coils)


class CoilSpring(Component):
    """A coil spring to a fixed point whose rate is a derived parameter, twice over.

    ``rate`` comes from a sympy expression, ``rate_from_helper`` from a Python helper;
    the force uses their mean, so both must be right for the deflection to be.
    """

    flange = Port(TRANSLATIONAL)
    shear_modulus = Parameter(79e9, unit="Pa", bounds=(0, None))
    wire_diameter = Parameter(0.01, unit="m", bounds=(0, None))
    coil_diameter = Parameter(0.08, unit="m", bounds=(0, None))
    active_coils = Parameter(6.0, bounds=(0, None))
    rate = DerivedParameter(
        lambda c: c.shear_modulus * c.wire_diameter**4 / (8 * c.coil_diameter**3 * c.active_coils),
        unit="N/m",
    )
    rate_from_helper = DerivedParameter(
        function=coil_stiffness,
        arguments=("shear_modulus", "wire_diameter", "coil_diameter", "active_coils"),
        unit="N/m",
    )
    force = Variable(unit="N")

    def equations(self):
        rate = (self.rate + self.rate_from_helper) / 2
        return [self.force - rate * self.flange.s, self.flange.f - self.force]


class Slider(Component):
    """A mass on one flange (written here to test registration in the process)."""

    flange = Port(TRANSLATIONAL)
    m = Parameter(2.0, unit="kg")
    v = Variable(start=0.0, unit="m/s")

    def equations(self):
        return [der(self.flange.s) - self.v, self.m * der(self.v) - self.flange.f]


@pytest.fixture
def registered(monkeypatch):
    """Register the two classes for this test only."""
    monkeypatch.setitem(registry.COMPONENTS.in_process, "test_coil_spring", CoilSpring)
    monkeypatch.setitem(registry.COMPONENTS.in_process, "test_slider", Slider)


def test_derived_parameters_follow_their_base_without_recompiling(tmp_path, registered):
    """A steady state under load gives x = F/k with k from both derived parameters.

    Changing the wire diameter changes k by (d'/d)⁴ at run time, with the same
    compiled module, and the generated module computes k in ``derived_parameters``.
    """
    assembly = {
        "components": {
            "spring": {"type": "test_coil_spring"},
            "body": {"type": "test_slider"},
            "load": {"type": "sine_force", "parameters": {"amplitude": 0.0, "offset": 100.0}},
        },
        "connections": [["spring.flange", "body.flange", "load.flange"]],
        "outputs": {"deflection": "body.flange.s"},
        "initial": "steady_state",
    }
    model = acausal.load(write_assembly(tmp_path, "coil", assembly)).compile()
    rate = coil_stiffness(79e9, 0.01, 0.08, 6.0)
    result = model.simulate(0.1, sample_rate=100)
    assert result["deflection"][0] == pytest.approx(100.0 / rate, rel=1e-9)
    thicker = model.simulate(0.1, parameters={"spring.wire_diameter": 0.012}, sample_rate=100)
    assert thicker["deflection"][0] == pytest.approx(100.0 / rate / 1.2**4, rel=1e-9)
    with open(model.module.__file__) as generated:
        source = generated.read()
    helper_line = [line for line in source.splitlines() if "coil_stiffness" in line]
    assert helper_line, "the helper is called from derived_parameters"
    with pytest.raises(acausal.AcausalError, match="derived"):
        model.simulate(0.1, parameters={"spring.rate": 1.0})


def test_input_differentiated_by_index_reduction(tmp_path, registered):
    """A position source moving a mass: the force is m·ẍ, the input's second derivative.

    Index reduction differentiates the input twice; the compiled spline supplies the
    derivatives, so the force matches -m·ω²·sin(ωt) to the spline's accuracy.
    """
    assembly = {
        "components": {
            "drive": {"type": "position_source"},
            "body": {"type": "test_slider", "parameters": {"m": 3.0}},
        },
        "connections": [["drive.flange", "body.flange"]],
        "inputs": {"position": {"to": "drive.position"}},
        "outputs": {"force": "body.flange.f", "position": "body.flange.s"},
    }
    model = acausal.load(write_assembly(tmp_path, "driven", assembly)).compile()
    report = model.check_report()
    assert report["states"] == 0 and report["index"] >= 2
    omega = 2 * np.pi * 2.0
    times = np.linspace(0.0, 1.5, 3001)
    result = model.simulate(
        1.0, inputs={"position": (times, np.sin(omega * times))}, sample_rate=200
    )
    inside = (result.time > 0.05) & (result.time < 0.95)
    expected = -3.0 * omega**2 * np.sin(omega * result.time)
    np.testing.assert_allclose(result["position"], np.sin(omega * result.time), atol=1e-9)
    np.testing.assert_allclose(
        result["force"][inside], expected[inside], atol=1e-3 * 3.0 * omega**2
    )


def test_registered_class_is_listed_and_keyed_by_its_source(registered):
    """A class registered in the process is found by name, described, and hashed by its file."""
    assert registry.load_component_class("test_slider") is Slider
    assert registry.source_files_for("test_slider")[0].name == "test_component_api.py"
    assert "test_coil_spring" in registry.describe_all()


def test_text_equations_with_a_table_and_a_regularisation_compile(tmp_path):
    """interp() and signed_sqrt() in YAML text compile to code that evaluates them."""
    assembly = {
        "components": {
            "tank": {
                "type": "equations",
                "parameters": {"area": 2.0, "outlet": 0.5},
                "variables": {"level": 4.0, "inflow": 0.0},
                "equations": [
                    "inflow = interp(time, [0, 1, 2], [0, 1, 1])",
                    "area*der(level) = inflow - outlet*signed_sqrt(level, 0.01)",
                ],
            }
        },
        "outputs": {"level": "tank.level", "inflow": "tank.inflow"},
    }
    model = acausal.load(write_assembly(tmp_path, "tank", assembly)).compile()
    result = model.simulate(2.0, sample_rate=100, rtol=1e-8)
    np.testing.assert_allclose(result["inflow"], np.clip(result.time, 0.0, 1.0), atol=1e-12)
    # Over the first second: 2·dh/dt = t - 0.5·sqrt(h); checked against scipy.
    from scipy.integrate import solve_ivp

    reference = solve_ivp(
        lambda t, h: [(min(t, 1.0) - 0.5 * np.sqrt(h[0])) / 2.0],
        (0.0, 2.0),
        [4.0],
        t_eval=result.time,
        rtol=1e-11,
        atol=1e-12,
    )
    np.testing.assert_allclose(result["level"], reference.y[0], rtol=1e-6)
