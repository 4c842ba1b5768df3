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
    run, _ = validation.one_run(
        "cavitation", "medium", {"cavitation": LOST_CHARGE}, LOST_CHARGE_GAP, 203, tmp_path, 2, 2.0
    )
    assert run["verdict"]["accepted"][:1] == ["cavitation"]
    # The candidate (a density law) against the generator (a cavity-volume state).
    assert run["fitted"]["cavitation"]["parameters"]["cavitation.charge_loss"] == pytest.approx(
        LOST_CHARGE, abs=0.06
    )
    assert run["gap_after"] < 0.5 * run["gap_before"]


def test_a_unit_within_tolerance_is_credited_with_nothing(tmp_path):
    run, _ = validation.one_run("null", "-", {}, 0.0, 490, tmp_path, 2, 2.0)
    assert run["verdict"]["accepted"] == []
