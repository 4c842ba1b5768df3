"""The decision: weighted Minkowski ranking (weight inside the sum), references, normalisation,
stability, and the non-dominated filter."""

from __future__ import annotations

import numpy as np
import pytest

from acausal.errors import InputDataError, UnknownNameError
from acausal.optimise.ranking import (
    minkowski_distance,
    non_dominated,
    normalise,
    rank_front,
    reference_point,
    stability_report,
)

PAPER = ["eps_DF", "eps_PSD", "eps_S"]
# A: a little off in force; B: loud; C: a bit of everything. Under the paper's
# defaults (p = 3, w = 1000, 1, 1, F0 = 0) by hand:
#   D_A = (1000·0.1³)^(1/3) = 1,  D_B = (5³)^(1/3) = 5,
#   D_C = (1000·0.02³ + 2³ + 2³)^(1/3) = 16.008^(1/3) ≈ 2.5203.
FRONT = np.array([[0.1, 0.0, 0.0], [0.0, 5.0, 0.0], [0.02, 2.0, 2.0]])


def test_minkowski_ranking_reproduces_the_hand_computed_order_weight_inside():
    ranking = rank_front(FRONT, PAPER, reference="zero")
    assert ranking["distance"] == pytest.approx([1.0, 5.0, 16.008 ** (1 / 3)], rel=1e-12)
    assert ranking["rank"].tolist() == [1, 3, 2]
    assert ranking["rank"].dtype.kind == "i"


def test_putting_the_weight_outside_the_power_would_give_another_order():
    # (Σ (w_j·|d_j|)^p)^(1/p): A = 100, B = 5, C = (20³ + 2³ + 2³)^(1/3) ≈ 20.02.
    weights, p = np.array([1000.0, 1.0, 1.0]), 3.0
    outside = ((weights * FRONT) ** p).sum(axis=1) ** (1 / p)
    assert outside == pytest.approx([100.0, 5.0, 8016.0 ** (1 / 3)])
    assert np.argsort(outside).tolist() == [1, 2, 0]
    inside = minkowski_distance(FRONT, PAPER, reference="zero")
    assert np.argsort(inside).tolist() == [0, 2, 1]


def test_a_weight_scales_its_distance_by_its_p_th_root():
    single = np.array([[0.5, 0.0, 0.0]])
    distance = minkowski_distance(single, PAPER, reference="zero")
    assert distance == pytest.approx([1000.0 ** (1 / 3) * 0.5])


SMALL = np.array([[1.0, 10.0], [2.0, 8.0], [4.0, 7.0]])


def test_references_ideal_zero_and_a_validated_design():
    names = ["a", "b"]
    assert reference_point(SMALL).tolist() == [1.0, 7.0]
    # Ideal (1, 7), p = 2: D = 3, √2, 3; the tie keeps the row order.
    ideal = rank_front(SMALL, names, exponent=2.0)
    assert ideal["distance"] == pytest.approx([3.0, np.sqrt(2.0), 3.0])
    assert ideal["rank"].tolist() == [2, 1, 3]
    # Zero: D = √101, √68, √65.
    zero = rank_front(SMALL, names, exponent=2.0, reference="zero")
    assert zero["distance"] == pytest.approx(np.sqrt([101.0, 68.0, 65.0]))
    assert zero["rank"].tolist() == [3, 2, 1]
    # A validated design's objectives, here row 0's: D = 0, √5, √18.
    validated = rank_front(SMALL, names, exponent=2.0, reference=[1.0, 10.0])
    assert validated["distance"] == pytest.approx(np.sqrt([0.0, 5.0, 18.0]))
    assert validated["rank"].tolist() == [1, 2, 3]


def test_bad_references_are_refused():
    with pytest.raises(InputDataError, match="unknown reference 'utopia'"):
        reference_point(SMALL, "utopia")
    with pytest.raises(InputDataError, match="not 2 finite values"):
        reference_point(SMALL, [1.0, 2.0, 3.0])
    with pytest.raises(InputDataError, match="not 2 finite values"):
        reference_point(SMALL, [1.0, np.nan])


def test_normalising_maps_ideal_to_zero_nadir_to_one_and_survives_a_constant_objective():
    front = np.array([[0.0, 5.0, 1.0], [10.0, 5.0, 3.0], [5.0, 5.0, 2.0]])
    scaled, point = normalise(front, [0.0, 7.0, 1.0])
    assert scaled.tolist() == [[0.0, 0.0, 0.0], [1.0, 0.0, 1.0], [0.5, 0.0, 0.5]]
    assert point.tolist() == [0.0, 2.0, 0.0]  # the constant column is only shifted
    names, unit = ["f", "g", "h"], {"f": 1.0, "g": 1.0, "h": 1.0}
    ranking = rank_front(front, names, unit, exponent=1.0, normalised=True)
    assert ranking["distance"] == pytest.approx([0.0, 2.0, 1.0])
    # A reference off the constant objective adds the same term to every design.
    shifted = rank_front(front, names, unit, 1.0, [0.0, 7.0, 1.0], normalised=True)
    assert shifted["distance"] == pytest.approx([2.0, 4.0, 3.0])
    assert shifted["rank"].tolist() == ranking["rank"].tolist() == [1, 3, 2]


def test_normalising_can_change_the_order():
    # Raw, the large-valued second objective decides; normalised, both count alike.
    front = np.array([[0.0, 1000.0], [1.0, 900.0], [0.6, 950.0]])
    names = ["small", "large"]
    raw = rank_front(front, names, exponent=1.0)
    assert raw["rank"].tolist() == [3, 1, 2]
    normalised = rank_front(front, names, exponent=1.0, normalised=True)
    assert normalised["distance"] == pytest.approx([1.0, 1.0, 1.1])
    assert normalised["rank"].tolist() == [1, 2, 3]


def test_stability_report_on_a_small_front():
    rows = stability_report(FRONT, PAPER, reference="zero", top=2)
    assert [row["change"] for row in rows] == [
        "eps_DF weight x2",
        "eps_DF weight /2",
        "eps_PSD weight x2",
        "eps_PSD weight /2",
        "eps_S weight x2",
        "eps_S weight /2",
        "p x2",
        "p /2",
    ]
    # p = 1.5 by hand: D_A = 10, D_B = 5, D_C = (3·√8)^(2/3) ≈ 4.16: C, B, A,
    # against the baseline's A, C, B; the baseline's top two {A, C} go to ranks 3, 1.
    halved = rows[-1]
    assert (halved["parameter"], halved["factor"]) == ("p", 0.5)
    assert halved["top_overlap"] == 1
    assert halved["kendall_tau"] == pytest.approx(-1.0)
    assert halved["max_rank_shift"] == 2
    for row in rows[:-1]:
        assert (row["top_overlap"], row["kendall_tau"], row["max_rank_shift"]) == (2, 1.0, 0)


def test_stability_report_follows_at_most_the_whole_front():
    rows = stability_report(FRONT, PAPER)  # top ten of three designs
    assert all(row["top_overlap"] <= 3 for row in rows)
    assert len(stability_report(FRONT[:1], PAPER, top=1)) == 8
    assert np.isnan(stability_report(FRONT[:1], PAPER, top=1)[0]["kendall_tau"])


def test_non_dominated_keeps_the_front_and_its_duplicates():
    evaluated = np.array([[1.0, 5.0], [2.0, 2.0], [3.0, 3.0], [5.0, 1.0], [2.0, 2.0], [6.0, 6.0]])
    assert non_dominated(evaluated).tolist() == [0, 1, 3, 4]


def test_weights_are_checked_against_the_objectives():
    with pytest.raises(UnknownNameError) as raised:
        rank_front(FRONT, PAPER, {"eps_SF": 2.0})
    assert "eps_S" in raised.value.hint
    with pytest.raises(InputDataError, match="finite and ≥ 0"):
        rank_front(FRONT, PAPER, {"eps_S": -1.0})
    # The paper's default weights apply only to the paper's objectives; others get 1.
    assert minkowski_distance(SMALL, ["a", "b"], exponent=1.0, reference="zero") == (
        pytest.approx([11.0, 10.0, 11.0])
    )


def test_bad_matrices_and_exponents_are_refused():
    with pytest.raises(InputDataError, match="NaN or infinite"):
        rank_front([[1.0, np.nan]], ["a", "b"])
    with pytest.raises(InputDataError, match="2 objective names for 3 columns"):
        rank_front(FRONT, ["a", "b"])
    with pytest.raises(InputDataError, match="exponent"):
        rank_front(FRONT, PAPER, exponent=0.0)
    with pytest.raises(InputDataError, match="not \\(designs, objectives\\)"):
        rank_front([1.0, 2.0], ["a", "b"])
