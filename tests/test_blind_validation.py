"""The fast tier of the blind validation, in the tests: the paper's monotube, hidden effects.

Each test writes a measurement set (three velocities, a 5 s NVH record) made by
a generator of :mod:`bench.generators` (not the library's candidate), with
nuisance within tolerance and noise, and diagnoses it blind against the
baseline with every built-in candidate (:mod:`bench.monotube_validation`).
About ten to thirty minutes each on two cores: marked slow.
"""

from __future__ import annotations

import pytest

from bench import monotube_validation as validation

pytestmark = pytest.mark.slow

# The medium magnitude of each generator (bisection on the effect-alone gap 3.2, as the
# bench finds it) and the seed of a run the bench recorded.
LOST_CHARGE, LOST_CHARGE_GAP = 0.614, 3.2


def test_a_lost_gas_charge_is_found_blind_and_its_size_recovered(tmp_path):
    run, report = validation.one_run(
        "cavitation", "medium", {"cavitation": LOST_CHARGE}, LOST_CHARGE_GAP, 203, tmp_path, 2, 2.0
    )
    assert run["verdict"]["accepted"][:1] == ["cavitation"]
    # The candidate (a density law) against the generator (a cavity-volume state).
    assert run["fitted"]["cavitation"]["parameters"]["cavitation.charge_loss"] == pytest.approx(
        LOST_CHARGE, abs=0.06
    )
    # Most of the excess gap closed. Not the gap halved: the PSD's 1.5 dB repeat spread
    # is a floor no model removes (this run: 3.57 → 2.13, a share of 0.70 closed).
    assert report["closed_share"] > 0.5


def test_a_unit_within_tolerance_is_credited_with_nothing(tmp_path):
    run, _ = validation.one_run("null", "-", {}, 0.0, 490, tmp_path, 2, 2.0)
    assert run["verdict"]["accepted"] == [] and run["verdict"]["out_of_spec"] == []


def test_compression_shims_beyond_spec_are_named_as_a_tolerance_not_as_physics(tmp_path):
    """Four tolerances thick: the calibration set absorbs it (the preload) unless released."""
    path = validation.BEYOND_SPEC_PATH
    run, report = validation.one_run(
        "beyond_spec", "medium", {"beyond_spec": 4.0}, 2.53, 331, tmp_path, 2, 2.0
    )
    assert run["verdict"] == {
        "status": "tolerance_out_of_spec",
        "accepted": [],
        "out_of_spec": [path],
    }
    # The unit's thickness: its drawn deviation, then 4 tolerances (of 5 %) thicker.
    truth = 100.0 * ((1.0 + run["nuisance"][path]) * 1.2 - 1.0)
    assert report["final"]["released_percent"][path] == pytest.approx(truth, abs=5.0)
