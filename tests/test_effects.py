"""The diagnosis's candidate effects (acausal.diagnose.effects) and the dynamic shim-stack valve.

Every built-in effect must reproduce the baseline at its null (the hypotheses
nest), change the model the way its physics says when switched on, and say
clearly where it does not apply.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import acausal
from acausal.design import load_design
from acausal.diagnose.effects import (
    ValveInertia,
    assembly_tree,
    available_effects,
    changed_model,
    effect_targets,
    heated_gas_charge,
)
from acausal.errors import InputDataError
from acausal.procedures import run_procedure

ON_RIG = "assemblies/monotube_on_rig.yaml"


@pytest.fixture(scope="module")
def rig_model():
    return acausal.load(ON_RIG).compile()


@pytest.fixture(scope="module")
def case2(rig_model):
    return load_design("catalogs/paper_case2.yaml", model=rig_model)


def _parameter_effects():
    # The effects that change values only: their changed model is the baseline's own.
    return [
        name
        for name, effect in available_effects().items()
        if type(effect).__name__ == "ParameterChange"
    ]


def _values(effect, model, base, theta_of):
    """The parameter overrides of ``effect`` at θ = theta_of(spec)."""
    targets = effect_targets(effect, {}, model)
    unit = {**model.default_parameters(), **base}
    values = dict(base)
    for name, spec in effect.parameters.items():
        for path, law in targets[name]:
            values[path] = law(theta_of(spec), path, unit)
    return values


@pytest.mark.parametrize("name", _parameter_effects())
def test_a_parameter_effect_at_its_null_is_the_baseline_exactly(name, rig_model, case2):
    effect = available_effects()[name]
    # No structural change: the changed model is the baseline's.
    assert changed_model(ON_RIG, [(effect, {})]).parameter_names == rig_model.parameter_names
    unit = {**rig_model.default_parameters(), **case2}
    for spec_name, targets in effect_targets(effect, {}, rig_model).items():
        null = effect.parameters[spec_name].null
        assert targets
        for path, law in targets:
            assert law(null, path, unit) == unit[path]


def test_the_built_in_library_names_the_issue_effects():
    assert {
        "friction",
        "cavitation",
        "aeration",
        "valve_inertia",
        "mount_hysteresis",
        "thermal",
        "rig_compliance",
    } <= set(available_effects())
    for effect in available_effects().values():
        for spec in effect.parameters.values():
            assert spec.low <= spec.null <= spec.high and spec.low < spec.high


def test_thermal_laws_are_the_ideal_gas_and_the_oil_expansion():
    baseline = {"gas.charge_pressure": 3.0e6, "gas.temperature": 300.0}
    assert heated_gas_charge(30.0, "gas.charge_pressure", baseline) == pytest.approx(3.3e6)
    thermal = available_effects()["thermal"]
    laws = {t.pattern: t.law for t in thermal.parameters["temperature_rise"].optional}
    assert laws["*.density"](10.0, "v.density", {"v.density": 870.0}) == pytest.approx(
        870.0 * (1 - 7.0e-3)
    )
    assert laws["*.viscosity"](20.0, "s.viscosity", {"s.viscosity": 0.02}) == pytest.approx(
        0.02 * math.exp(-0.7)
    )


def _fv(model, parameters):
    table = run_procedure(model, "fv", parameters=parameters, velocities=(0.13, 1.05, 1.57))
    return np.array(table["rebound"]), np.array(table["compression"])


def test_a_lost_gas_charge_saturates_the_compression_force(rig_model, case2):
    """Monotube: the rebound chamber cavitates once the compression Δp exceeds the charge."""
    cavitation = available_effects()["cavitation"]
    _, before = _fv(rig_model, case2)
    _, after = _fv(rig_model, _values(cavitation, rig_model, case2, lambda spec: 0.8))
    assert after[0] == pytest.approx(before[0], rel=0.02)  # low speed: Δp below the charge
    assert after[2] < 0.6 * before[2]
    # The force levels off: the 1.05 → 1.57 m/s rise shrinks.
    assert after[2] - after[1] < 0.5 * (before[2] - before[1])


def test_entrained_gas_softens_the_high_speed_force(rig_model, case2):
    aeration = available_effects()["aeration"]
    rebound_before, compression_before = _fv(rig_model, case2)
    rebound, compression = _fv(
        rig_model, _values(aeration, rig_model, case2, lambda spec: spec.high)
    )
    assert np.all(compression < compression_before) and np.all(rebound < rebound_before)
    # Compressibility costs more force at speed (lost motion grows with force).
    assert (compression_before[2] - compression[2]) > 3 * (compression_before[0] - compression[0])


LAG_CIRCUIT = """\
description: a shim-stack valve between two held pressures
components:
  high_level: {type: constant, parameters: {value: 2.0e6}}
  low_level: {type: constant, parameters: {value: 1.0e5}}
  high: {type: pressure_source}
  low: {type: pressure_source}
  valve:
    type: dynamic_shim_stack_valve
    parameters: {shim_thickness: 0.25e-3, shim_count: 2, sealing_diameter: 34.0e-3,
                 minimal_shim_diameter: 23.0e-3, clamp_diameter: 10.0e-3,
                 seat_diameter: 33.0e-3, preload_deflection: 0.02e-3,
                 hst_diameter: 10.0e-3, port_area: 1.6e-4, natural_frequency: 200.0}
connections:
  - [high_level.output, high.pressure]
  - [low_level.output, low.pressure]
  - [high.port, valve.a]
  - [low.port, valve.b]
outputs:
  lift: valve.lift
  flow: valve.a.m_flow
"""


def test_the_dynamic_valve_lift_is_the_critically_damped_step_response(tmp_path):
    """Held pressures: the static valve's lift L is constant, the dynamic one's
    L·(1 − (1 + ωt)·e^(−ωt)), ω = 2π·f_n."""
    (tmp_path / "lag.yaml").write_text(LAG_CIRCUIT)
    static = LAG_CIRCUIT.replace("dynamic_shim_stack_valve", "shim_stack_valve").replace(
        ", natural_frequency: 200.0", ""
    )
    # A model without states: every variable an alias of the parameters (it once
    # generated megabytes of code and ran numba out of memory).
    (tmp_path / "static.yaml").write_text(static)
    lagged = acausal.load(tmp_path / "lag.yaml").compile().simulate(0.03, sample_rate=5000.0)
    settled = acausal.load(tmp_path / "static.yaml").compile().simulate(0.03, sample_rate=5000.0)
    lift = settled["lift"][-1]
    assert lift > 1e-5 and np.ptp(settled["lift"]) == 0.0  # 19 bar opens the stack
    omega_t = 2 * np.pi * 200.0 * lagged.time
    expected = lift * (1.0 - (1.0 + omega_t) * np.exp(-omega_t))
    assert np.max(np.abs(lagged["lift"] - expected)) < 1e-3 * lift
    assert lagged["flow"][-1] == pytest.approx(settled["flow"][-1], rel=1e-5)


def test_valve_inertia_swaps_the_stacks_inside_the_damper_only():
    tree = assembly_tree(Path(ON_RIG))
    changed = ValveInertia.apply(tree, {})
    damper = changed["components"]["damper"]["document"]["components"]
    assert damper["rebound_valve"]["type"] == "dynamic_shim_stack_valve"
    assert damper["compression_valve"]["type"] == "dynamic_shim_stack_valve"
    assert tree["components"]["damper"]["document"]["components"]["rebound_valve"]["type"] == (
        "shim_stack_valve"
    )  # the baseline's tree is left alone
    assert changed["components"]["rig"] == tree["components"]["rig"]


@pytest.mark.slow
def test_valve_inertia_at_its_null_is_the_baseline_to_far_below_the_noise(rig_model, case2):
    model = changed_model(ON_RIG, [(ValveInertia, {})])
    null = _values(ValveInertia, model, case2, lambda spec: spec.null)
    assert null["damper.rebound_valve.natural_frequency"] == pytest.approx(4.0e4)
    rebound_before, compression_before = _fv(rig_model, case2)
    rebound, compression = _fv(model, null)  # a 40 kHz stack, the null
    assert np.max(np.abs(rebound - rebound_before) / rebound_before) < 1e-3
    assert np.max(np.abs(compression - compression_before) / compression_before) < 1e-3


def test_an_effect_outside_its_assembly_is_a_clear_error(tmp_path):
    (tmp_path / "lag.yaml").write_text(LAG_CIRCUIT)
    aeration = available_effects()["aeration"]
    with pytest.raises(InputDataError, match="aeration does not apply") as error:
        changed_model(tmp_path / "lag.yaml", [(aeration, {})])
    assert "within" in error.value.hint
    with pytest.raises(InputDataError, match="not a sub-assembly|no component"):
        changed_model(tmp_path / "lag.yaml", [(ValveInertia, {"within": "valve"})])
