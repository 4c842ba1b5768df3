"""Initialisation: start values as initial conditions or guesses, fixed values, steady state."""

from __future__ import annotations

import numpy as np
import pytest
from assembly_files import write_assembly

import acausal

SPRING_MASS = {
    "components": {
        "frame": {"type": "fixed"},
        "spring": {"type": "spring", "parameters": {"c": 400.0}},
        "damper": {"type": "damper", "parameters": {"d": 30.0}},
        "body": {"type": "mass", "parameters": {"m": 2.0}, "start": {"flange.s": 0.3}},
        "load": {"type": "sine_force", "parameters": {"amplitude": 0.0, "offset": 20.0}},
    },
    "connections": [
        ["frame.flange", "spring.flange_a", "damper.flange_a"],
        ["spring.flange_b", "damper.flange_b", "body.flange", "load.flange"],
    ],
    "outputs": {"position": "body.flange.s", "velocity": "body.v"},
}


def test_steady_state_starts_at_the_static_deflection(tmp_path):
    """``initial: steady_state`` solves der(x) = 0: the spring carries the load, x = F/c, v = 0."""
    path = write_assembly(tmp_path, "steady", {**SPRING_MASS, "initial": "steady_state"})
    model = acausal.load(path).compile()
    result = model.simulate(0.5, parameters={"load.offset": 30.0}, sample_rate=100)
    assert result["position"][0] == pytest.approx(30.0 / 400.0, rel=1e-9)
    assert np.max(np.abs(result["position"] - 30.0 / 400.0)) < 1e-9
    assert np.max(np.abs(result["velocity"])) < 1e-9


def test_state_start_values_are_initial_conditions(tmp_path):
    """A start value on a selected state is its initial condition, reported as fixed."""
    model = acausal.load(write_assembly(tmp_path, "released", SPRING_MASS)).compile()
    result = model.simulate(0.1, sample_rate=1000)
    assert result["position"][0] == pytest.approx(0.3)
    fixed = {item["variable"]: item["value"] for item in result.initial["fixed"]}
    assert fixed["body.flange.s"] == pytest.approx(0.3)
    # Released from 0.3 m with the equilibrium at 0.05 m, the mass moves towards it.
    assert result["position"][-1] < 0.3
