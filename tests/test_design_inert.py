"""No design variable of the paper's Table 6 is inert on the monotube on the rig.

Each variable is set to its lowest and its highest code, the others at case 2,
and a procedure output it should move must move by more than a stated amount:

- valve variables (x1–x4, x7–x12): the peak force of the valve's own direction at
  0.13 (bleed), 0.52 and 1.57 m/s (HST) must change by more than ``FORCE_CHANGE``
  at one of them. The procedure holds each achieved velocity within 1 %, which
  can move a force by up to about 2 % between two runs, so 3 % is a real effect;
- top-mount multipliers (x5, x6): the rod acceleration PSD (a 6 s record) must
  change by more than the paper's repeatability of 1.5 dB at one read-out frequency.

One compiled model serves every run (changing a design never recompiles).
"""

from __future__ import annotations

from pathlib import Path

import pytest

import acausal
from acausal import run_procedure
from acausal.design import DesignSpace
from acausal.model.yaml_source import load_yaml

REPOSITORY = Path(__file__).resolve().parent.parent
ASSEMBLY = REPOSITORY / "assemblies" / "monotube_on_rig.yaml"
TABLE_6 = REPOSITORY / "catalogs" / "paper_table6.yaml"
CASE_2 = dict(load_yaml(REPOSITORY / "catalogs" / "paper_case2.yaml").data["codes"])
SPACE = DesignSpace.load(TABLE_6)

VELOCITIES = (0.13, 0.52, 1.57)
FORCE_CHANGE = 0.03
PSD_CHANGE_DB = 1.5
NVH_DURATION = 6.0
# The direction whose force each valve variable sets.
VALVE_VARIABLES = {
    "x1": "compression",
    "x2": "compression",
    "x3": "rebound",
    "x4": "rebound",
    "x7": "compression",
    "x8": "compression",
    "x9": "rebound",
    "x10": "rebound",
    "x11": "compression",
    "x12": "rebound",
}
MOUNT_VARIABLES = ("x5", "x6")


@pytest.fixture(scope="module")
def model():
    return acausal.load(ASSEMBLY).compile()


def extremes(name: str) -> list[dict]:
    """The designs with ``name`` at its lowest and highest code, the others at case 2."""
    count = len(SPACE.variables[name].values)
    return [{"design_space": str(TABLE_6), "codes": {**CASE_2, name: code}} for code in (1, count)]


@pytest.mark.parametrize(("name", "direction"), VALVE_VARIABLES.items())
def test_valve_variable_changes_the_peak_force(model, name, direction):
    low, high = (
        run_procedure(model, "fv", design=design, velocities=VELOCITIES)[direction]
        for design in extremes(name)
    )
    changes = [abs(b - a) / a for a, b in zip(low, high, strict=True)]
    assert max(changes) > FORCE_CHANGE, (
        f"{name} ({SPACE.variables[name].description}) changes the {direction} force at "
        f"{VELOCITIES} m/s by only {[f'{c:.1%}' for c in changes]}"
    )


@pytest.mark.parametrize("name", MOUNT_VARIABLES)
def test_mount_variable_changes_the_rod_acceleration_psd(model, name):
    low, high = (
        run_procedure(model, "nvh", design=design, duration=NVH_DURATION)["psd_dB"]
        for design in extremes(name)
    )
    change = max(abs(b - a) for a, b in zip(low, high, strict=True))
    assert change > PSD_CHANGE_DB, f"{name} changes the PSD by only {change:.2f} dB"
