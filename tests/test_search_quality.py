"""The search's quality on the paper's sub-space x1–x4, against its enumerated true front.

``tests/data/paper_x1_x4.csv`` holds all 3,969 designs of the sub-space (x5–x12
at case 2) simulated once with the real model by ``bench/search_quality.py
enumerate``. The searches here run through the study machinery (batch
evaluator, store, budget, duplicate elimination) but look designs up in that
table, so they test the search, not the model. Hypervolume is normalised to
the true front's ideal–nadir range with the reference point 1.1 in each
objective (acausal.optimise.quality).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from acausal.errors import InputDataError
from acausal.optimise.quality import (
    EnumeratedSpace,
    front_of,
    objectives_of,
    random_search,
    relative_hypervolume,
    replay_search,
)
from acausal.optimise.study import load_study

DATA = Path(__file__).resolve().parent / "data"
STUDY = load_study("studies/paper_x1_x4.yaml")
BUDGET = 595  # 15 % of the 3,969 designs
SEEDS = range(11)


@pytest.fixture(scope="module")
def space():
    return EnumeratedSpace(DATA / "paper_x1_x4.csv", STUDY.variables, STUDY.objectives)


def test_the_table_is_the_whole_sub_space_with_case_2_scoring_zero(space):
    assert len(space.designs) == 7 * 9 * 7 * 9 == 3969
    case_2 = space.designs[STUDY.reference_codes]
    assert case_2 is not None and case_2[1] == case_2[2] == 0.0  # eps_PSD, eps_S
    assert space.header["fixed"] == "x5=2, x6=8, x7=5, x8=5, x9=5, x10=6, x11=2, x12=2"


def test_nsga2_reaches_98_percent_of_the_true_front_and_beats_random_search(space, tmp_path):
    searched, drawn = [], []
    for seed in SEEDS:
        run = replay_search(STUDY, space, tmp_path / str(seed), seed, budget=BUDGET)
        # The budget is spent on distinct designs, none twice.
        assert len(run) == len({e.codes for e in run}) == BUDGET
        searched.append(relative_hypervolume(space, front_of(objectives_of(run, STUDY.objectives))))
        drawn.append(relative_hypervolume(space, front_of(random_search(space, BUDGET, seed))))
    assert np.median(searched) >= 0.98, searched
    assert np.median(searched) > np.median(drawn), (searched, drawn)


def test_a_damaged_table_names_its_row(space, tmp_path):
    text = (DATA / "paper_x1_x4.csv").read_text().splitlines()
    header_lines = sum(line.startswith("#") for line in text)
    text[header_lines + 3] = "1,1,one,1,0,0,0,ok"
    damaged = tmp_path / "damaged.csv"
    damaged.write_text("\n".join(text) + "\n")
    with pytest.raises(InputDataError, match=rf"damaged\.csv:{header_lines + 4}: a code"):
        EnumeratedSpace(damaged, STUDY.variables, STUDY.objectives)
