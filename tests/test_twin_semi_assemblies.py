"""The twin-tube and semi-active dampers on the MTS 858 rig (issue 3, Assemblies and Tests).

``assemblies/twintube_on_rig.yaml`` and ``assemblies/semiactive_on_rig.yaml`` declare the
signal contract of ``monotube_on_rig.yaml``, so the generic procedures drive them
unchanged; the semi-active one also declares the input ``current`` [A] (default 1.0 A),
held constant for a procedure run through ``parameters={"current": ...}`` or
``--set current=...``. Each assembly is compiled once per module (~10–20 s cold).
The quick tests run short force–velocity programmes; every procedure at full length
is ``slow``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from assembly_files import compile_in_new_folder

import acausal
from acausal.errors import UnknownNameError
from acausal.procedures.force_velocity import force_velocity

ASSEMBLIES = Path(__file__).resolve().parent.parent / "assemblies"
TWIN_TUBE = ASSEMBLIES / "twintube_on_rig.yaml"
SEMI_ACTIVE = ASSEMBLIES / "semiactive_on_rig.yaml"
CONTRACT_OUTPUTS = {
    "force",
    "stroke",
    "rod_acceleration",
    "shim_stress_rebound",
    "shim_stress_compression",
}
RESERVE_CHARGE = 2.5e5  # Pa, twintube.yaml
# Below ~1–10 kPa absolute a cavity forms (damper-physics.md §3, option (c)).
CAVITATION_PRESSURE = 1.0e4
# monotube_on_rig.yaml, paper case 2, rebound at 0.26 / 1.05 m/s [N] (assemblies/README.md):
# the monotube's piston geometry with membrane coefficient 0.488, port 160 mm^2, HST
# 0.40 mm at 0.025 mm, rebound preload 0.02 mm (the twin-tube's rebound stack is the same)
MONOTUBE_REBOUND = (224.0, 808.0)
PAPER_STRESS_CEILING = 600.0  # MPa, the paper's 100–600 MPa shim stresses


@pytest.fixture(scope="module")
def twin_tube():
    return acausal.load(TWIN_TUBE).compile()


@pytest.fixture(scope="module")
def semi_active():
    return acausal.load(SEMI_ACTIVE).compile()


# -- signal contract -----------------------------------------------------------------------


@pytest.mark.parametrize("path", [TWIN_TUBE, SEMI_ACTIVE], ids=["twintube", "semiactive"])
def test_declares_the_signal_contract_of_the_monotube_on_the_rig(path):
    """Same displacement input and procedure outputs as monotube_on_rig.yaml, same paths."""
    monotube = yaml.safe_load((ASSEMBLIES / "monotube_on_rig.yaml").read_text())
    declared = yaml.safe_load(path.read_text())
    assert declared["inputs"]["displacement_command"] == monotube["inputs"]["displacement_command"]
    assert set(declared["outputs"]) >= CONTRACT_OUTPUTS
    for name in ("force", "stroke", "rod_acceleration"):
        assert declared["outputs"][name] == monotube["outputs"][name]


def test_semi_active_current_is_an_input_with_a_default(semi_active):
    assert semi_active.inputs == ["displacement_command", "current"]
    current = next(i for i in semi_active.metadata["inputs"] if i["name"] == "current")
    assert current["default"] == 1.0


# -- core: an input's default is settable like a parameter ---------------------------------


def test_a_parameter_override_naming_an_input_sets_it_constant(tmp_path_factory):
    """``parameters={"u": c}`` holds input u at c beside the parameters; ``inputs=`` wins."""
    model = compile_in_new_folder(
        tmp_path_factory,
        "input_default",
        {
            "components": {
                "lag": {
                    "type": "equations",
                    "parameters": {"tau": 0.1},
                    "ports": {"u": {"domain": "signal", "direction": "input"}},
                    "variables": {"x": 0.0},
                    "equations": ["tau*der(x) = u.u - x"],
                }
            },
            "inputs": {"u": {"to": "lag.u", "default": 2.0}},
            "outputs": {"x": "lag.x"},
        },
    )
    runs = {
        label: model.simulate(2.0, **options)
        for label, options in {
            "default": {},
            "set": {"parameters": {"u": 5.0, "lag.tau": 0.05}},
            "inputs win": {"parameters": {"u": 5.0}, "inputs": {"u": -1.0}},
        }.items()
    }
    assert runs["default"]["x"][-1] == pytest.approx(2.0, rel=1e-5)
    assert runs["set"]["x"][-1] == pytest.approx(5.0, rel=1e-5)
    at_tau = int(np.argmin(np.abs(runs["set"].time - 0.05)))
    assert runs["set"]["x"][at_tau] == pytest.approx(5.0 * (1 - np.exp(-1.0)), rel=1e-4)
    assert runs["inputs win"]["x"][-1] == pytest.approx(-1.0, rel=1e-5)
    with pytest.raises(UnknownNameError, match="no parameter 'v'"):
        model.simulate(1.0, parameters={"v": 1.0})


# -- twin-tube -----------------------------------------------------------------------------


def test_twin_tube_force_velocity_smoke(twin_tube):
    """Forces rise with velocity in both directions, in the monotube's range (hundreds of N).

    The piston and its rebound stack are the monotube's, so the rebound force is the
    monotube's case-2 model (224 / 808 N at 0.26 / 1.05 m/s, assemblies/README.md); the
    compression force adds the base valve's Δp_base·A_r to a softer piston stack.
    """
    table = acausal.run_procedure(twin_tube, "fv", velocities=(0.26, 1.05))
    low, high = table["rebound"]
    assert low == pytest.approx(MONOTUBE_REBOUND[0], rel=0.05)
    assert high == pytest.approx(MONOTUBE_REBOUND[1], rel=0.05)
    low, high = table["compression"]
    assert 300.0 < low < 600.0 and 900.0 < high < 1500.0, (low, high)
    for direction in ("rebound", "compression"):
        low, high = table[direction]
        assert high > 1.8 * low, (direction, low, high)


def test_twin_tube_peak_shim_stress_at_2_5_m_s_is_inside_the_paper_range(twin_tube):
    """Every stack (piston rebound and compression, base) stays in 100–600 MPa at 2.5 m/s.

    The stress programme's top point (its peaks are the largest over the cycle); the base
    stack, outside the procedure's signal contract, is read from the same run.
    """
    outputs = ("shim_stress_rebound", "shim_stress_compression", "shim_stress_base")
    point = force_velocity(twin_tube, velocities=(2.5,), extra_outputs=outputs).points[0]
    for name in outputs:
        peak = point.outputs[name].max() / 1e6
        assert 100.0 < peak < PAPER_STRESS_CEILING, (name, peak)


def test_twin_tube_reserve_and_compression_chamber_stay_above_vapour(twin_tube):
    """At 1.57 m/s the reserve stays near its charge and the compression chamber never cavitates.

    The compression chamber is refilled from the reserve through the intake check, so it
    stays above the reserve pressure minus the intake drop (~0.3 bar), far above vapour.
    The rebound chamber dips below the reserve charge (to ~1.2 bar) after the
    rebound-to-compression reversal: the base valve needs ~8.8 bar to crack, built up only
    by the rod volume compressing the oil between piston and base, while the piston
    compression stack already passes oil into the expanding rebound chamber (the
    twin-tube's reversal lag). With the monotube's 160 mm^2 piston port the compression
    stack's low-speed drop is smaller, so the dip stays above the ~1 bar air-saturation
    pressure at this speed (it falls below 1 bar from ~2 m/s, not asserted here).
    """
    pressures = ("reserve_pressure", "compression_pressure", "rebound_pressure")
    point = force_velocity(twin_tube, velocities=(1.57,), extra_outputs=pressures).points[0]
    reserve = point.outputs["reserve_pressure"]
    compression = point.outputs["compression_pressure"]
    rebound = point.outputs["rebound_pressure"]
    assert reserve.min() > 0.9 * RESERVE_CHARGE and reserve.max() < 1.1 * RESERVE_CHARGE
    assert compression.min() > reserve.min() - 0.5e5
    assert compression.max() > 1.0e6, "the base valve must load the compression chamber"
    assert CAVITATION_PRESSURE < rebound.min() < RESERVE_CHARGE, "the reversal dip moved"
    assert np.mean(rebound < 1.0e5) < 0.1, "the dip must stay a short transient"


# -- semi-active ---------------------------------------------------------------------------


def test_semi_active_force_rises_with_current(semi_active):
    """At 0.52 m/s the force rises strictly with current (0.3, 1.0, 1.8 A) in both directions.

    The set pressure rises 0.8 MPa/A on the 9.05 cm² annulus, so each step of the
    current adds at least half its pressure force (the valve stays open).
    """
    currents = (0.3, 1.0, 1.8)
    tables = [
        acausal.run_procedure(semi_active, "fv", parameters={"current": i}, velocities=(0.52,))
        for i in currents
    ]
    for direction in ("rebound", "compression"):
        forces = [table[direction][0] for table in tables]
        steps = np.diff(forces)
        pressure_force = 0.8e6 * np.diff(currents) * 9.04967e-4
        assert np.all(steps > 0.5 * pressure_force), (direction, forces)
        assert forces[0] > 300.0 and forces[-1] < 2500.0, (direction, forces)


def test_semi_active_current_from_the_command_line(semi_active, tmp_path, capsys):
    """``--set current=1.8`` reaches the input: a harder damper than the 1.0 A default."""
    from acausal.cli import main

    forces = []
    for extra in ([], ["--set", "current=1.8"]):
        arguments = [str(SEMI_ACTIVE), "--procedure", "fv", "--velocities", "0.26"]
        assert main(["simulate", *arguments, *extra, "--out", str(tmp_path), "--json"]) == 0
        forces.append(json.loads(capsys.readouterr().out)["rebound"][0])
    assert forces[1] > forces[0] + 400.0


# -- every procedure, full length ----------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("name", ["twin_tube", "semi_active"])
def test_every_procedure_runs(name, request):
    """fv at the paper's six velocities, nvh on a 4 s record, stress at 1.5–2.5 m/s."""
    model = request.getfixturevalue(name)
    fv = acausal.run_procedure(model, "fv")
    for direction in ("rebound", "compression"):
        assert np.all(np.diff(fv[direction]) > 0), (direction, fv[direction])
        assert fv[direction][0] > 100.0 and fv[direction][-1] < 2500.0
    nvh = acausal.run_procedure(model, "nvh", duration=4.0)
    assert nvh["frequency"][0] == 70 and len(nvh["psd_dB"]) == len(nvh["frequency"])
    assert np.all(np.isfinite(nvh["psd_dB"]))
    stress = acausal.run_procedure(model, "stress")
    for direction in ("rebound", "compression"):
        peaks = stress[f"{direction}_MPa"]
        assert np.all(np.diff(peaks) >= 0) and peaks[-1] > peaks[0], (direction, peaks)
        assert 100.0 < peaks[-1] < PAPER_STRESS_CEILING, (direction, peaks)


def test_the_twin_tube_design_space_is_made_of_the_models_parameters(twin_tube):
    """Every slot the catalogue space sets is a parameter, and the material choice acts.

    A 1.4310 stainless shim (E = 190 GPa) in place of the same 51CrV4 shim
    (206 GPa) is a softer stack: less rebound force at the same velocity.
    """
    from acausal.design import DesignSpace, load_design

    space = DesignSpace.load(ASSEMBLIES.parent / "catalogs" / "twintube_space.yaml")
    space.check_slots(twin_tube)
    reference = load_design(
        ASSEMBLIES.parent / "catalogs" / "twintube_reference.yaml", model=twin_tube
    )
    codes = {"rebound_shim": space.variables["rebound_shim"].values.index("0.25mm-1.4310") + 1}
    stainless = {**reference, **space.variables["rebound_shim"].decode(codes["rebound_shim"])}
    forces = {
        label: acausal.run_procedure(twin_tube, "fv", parameters=design, velocities=(1.05,))[
            "rebound"
        ][0]
        for label, design in {"51CrV4": reference, "1.4310": stainless}.items()
    }
    assert forces["1.4310"] < 0.99 * forces["51CrV4"], forces
