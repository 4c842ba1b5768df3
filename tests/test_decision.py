"""The decision after the front: a study's ``decision:`` block, the report, Table 8's layout.

No simulation: the study files are parsed (nothing compiles) and the front is a
hand-written set of evaluations with known objectives.
"""

from __future__ import annotations

import json

import pytest
import yaml

from acausal.errors import AcausalError
from acausal.optimise.decision import decide, write_decision
from acausal.optimise.store import Evaluation
from acausal.optimise.study import load_study

SPACE = {
    "variables": {
        "spring": {"slot": "spring.c", "unit": "-", "values": [200, 500, 1000]},
        "mass": {"slot": "body.m", "unit": "kg", "values": [0.5, 1.0, 2.0]},
    }
}
# (codes, travel, force change): A, B, C and the validated design V
FRONT = {"A": ((1, 1), 0.0, 3.0), "B": ((2, 2), 2.0, 1.0), "C": ((3, 1), 1.0, 4.0)}
VALIDATED = ((3, 3), 1.0, 1.0)


def study_with(tmp_path, decision):
    files = {
        "model.yaml": {"components": {}},
        "space.yaml": SPACE,
        "validated.yaml": {"design_space": "space.yaml", "codes": {"spring": 3, "mass": 3}},
        "study.yaml": {
            "assembly": "model.yaml",
            "design_space": "space.yaml",
            "objectives": ["eps_DF", "eps_S"],
            "procedures": {"fv": {}, "stress": {}},
            "budget": 10,
            "decision": decision,
        },
    }
    for name, content in files.items():
        (tmp_path / name).write_text(yaml.safe_dump(content, sort_keys=False))
    return load_study(tmp_path / "study.yaml")


def evaluation(study, codes, first, second) -> Evaluation:
    return Evaluation(
        "m",
        "s",
        codes,
        study.written_values(codes),
        {},
        {"eps_DF": first, "eps_S": second},
    )


def test_ranking_to_a_validated_design_with_the_weight_inside_the_sum(tmp_path):
    """D = (8·|a − 1|³ + |b − 1|³)^(1/3) to V = (1, 1): A 16^(1/3), B 2, C 3 → B, A, C."""
    study = study_with(
        tmp_path,
        {"exponent": 3, "weights": {"eps_DF": 8, "eps_S": 1}, "reference": "design validated.yaml"},
    )
    assert study.decision.reference_codes == (3, 3)
    front = [evaluation(study, *FRONT[name]) for name in "ABC"]
    report = decide(study, front, evaluation(study, *VALIDATED))
    assert [row["codes"] for row in report["ranking"]] == [
        {"spring": 2, "mass": 2},
        {"spring": 1, "mass": 1},
        {"spring": 3, "mass": 1},
    ]
    assert [row["distance"] for row in report["ranking"]] == pytest.approx(
        [2.0, 16 ** (1 / 3), 3.0]
    )
    assert report["reference_point"] == {"eps_DF": 1.0, "eps_S": 1.0}
    assert report["reference"] == "design validated.yaml"
    # The stability report follows the whole (small) front: 2 objectives x 2 + p x 2 rows.
    assert report["top"] == 3 and len(report["stability"]["raw"]) == 6


def test_zero_reference_and_normalised_ranks_are_reported(tmp_path):
    """To zero with equal weights, p = 1: A 3, B 3, C 5; ties keep the front's order."""
    study = study_with(tmp_path, {"exponent": 1, "weights": {"eps_DF": 1}, "reference": "zero"})
    front = [evaluation(study, *FRONT[name]) for name in "ABC"]
    report = decide(study, front)
    assert [row["distance"] for row in report["ranking"]] == [3.0, 3.0, 5.0]
    # Normalised to the front's ideal-nadir range: A (0, 2/3), B (1, 0), C (1/2, 1).
    ranks = {json.dumps(row["codes"]): row["rank_normalised"] for row in report["ranking"]}
    assert ranks[json.dumps({"spring": 1, "mass": 1})] == 1


def test_decision_files_decode_the_best_designs(tmp_path):
    study = study_with(tmp_path, None)
    front = [evaluation(study, *FRONT[name]) for name in "ABC"]
    paths = write_decision(study, decide(study, front), tmp_path / "out")
    assert [path.name for path in paths] == ["decision.json", "decision.md"]
    table = (tmp_path / "out" / "decision.md").read_text()
    # The paper's defaults: the ideal point, p = 3, weight 1000 on eps_DF.
    assert "ideal point, p = 3, weights eps_DF 1000, eps_S 1" in table
    assert "| mass | 0.5 kg (#1) |" in table  # A, ranked first, decoded as the catalogue writes it
    assert "| eps_DF weight x2 |" in table and "| p /2 |" in table
    assert json.loads(paths[0].read_text())["front_size"] == 3


@pytest.mark.parametrize(
    ("decision", "words"),
    [
        ({"weights": {"eps_PSD": 1}}, ["'eps_PSD', which is not an objective"]),
        ({"weights": {"eps_DF": -1}}, ["must be ≥ 0"]),
        ({"exponent": 0}, ["must be positive"]),
        ({"reference": "nearest"}, ["not ideal, zero or 'design FILE'"]),
        ({"reference": "design missing.yaml"}, ["missing.yaml"]),
        ({"top": 0}, ["at least 1"]),
        ({"colour": "red"}, ["unknown key 'colour'"]),
    ],
)
def test_bad_decisions_name_the_study_line(tmp_path, decision, words):
    with pytest.raises(AcausalError) as caught:
        study_with(tmp_path, decision)
    error = caught.value
    assert error.location.file == str(tmp_path / "study.yaml") and error.location.line, str(error)
    for word in words:
        assert word in str(error)
