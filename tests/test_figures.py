"""The study's figures: parallel coordinates of the front and the top designs, from made-up results."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from acausal.objectives.band import load_force_velocity_band
from acausal.optimise.figures import plot_parallel_coordinates, plot_top_designs
from acausal.optimise.store import Evaluation
from acausal.optimise.study import load_study
from acausal.procedures.nvh import READ_OUT_FREQUENCIES
from acausal.procedures.stress import STRESS_VELOCITIES

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
VELOCITIES = (0.13, 0.26, 0.39, 0.52, 1.05, 1.57)


@pytest.fixture(scope="module")
def study():
    return load_study("assemblies/studies/paper.yaml")


def results(scale: float) -> dict:
    """Raw procedure results in the shapes the fv, nvh and stress procedures produce."""
    frequency = list(READ_OUT_FREQUENCIES)
    return {
        "fv": {
            "velocity": list(VELOCITIES),
            "rebound": [scale * 800.0 * v**0.7 for v in VELOCITIES],
            "compression": [scale * 1200.0 * v**0.7 for v in VELOCITIES],
            "achieved_velocity": {"rebound": list(VELOCITIES), "compression": list(VELOCITIES)},
            "force_at_peak_velocity": {
                "rebound": [scale * 780.0 * v**0.7 for v in VELOCITIES],
                "compression": [scale * 1180.0 * v**0.7 for v in VELOCITIES],
            },
        },
        "nvh": {"frequency": frequency, "psd_dB": [scale * 10.0 - 0.05 * f for f in frequency]},
        "stress": {
            "velocity": list(STRESS_VELOCITIES),
            "rebound_MPa": [scale * 400.0 * v for v in STRESS_VELOCITIES],
            "compression_MPa": [scale * 300.0 * v for v in STRESS_VELOCITIES],
            "life_cycles": {"rebound": [1e7, 1e6, None], "compression": [1e8, 1e7, 1e6]},
        },
    }


def evaluation(study, codes, objectives, scale: float = 1.0, procedures=None) -> Evaluation:
    table = results(scale)
    return Evaluation(
        "model",
        "settings",
        tuple(codes),
        values=study.written_values(codes),
        results={name: table[name] for name in procedures or table},
        objectives=dict(zip(study.objectives, objectives, strict=True)),
    )


def front_of(study, count: int, seed: int = 3) -> list[Evaluation]:
    generator = np.random.default_rng(seed)
    return [
        evaluation(
            study,
            [int(generator.integers(1, levels + 1)) for levels in study.levels],
            generator.uniform(-20.0, 40.0, len(study.objectives)),
            scale=generator.uniform(0.8, 1.2),
        )
        for _ in range(count)
    ]


def assert_png(path) -> None:
    assert path.is_file()
    assert path.read_bytes()[:8] == PNG_SIGNATURE


def test_parallel_coordinates_of_a_front(study, tmp_path):
    front = front_of(study, 25)
    path = tmp_path / "parallel_coordinates.png"
    plot_parallel_coordinates(study, front, np.arange(len(front))[::-1] + 1, path)
    assert_png(path)


def test_parallel_coordinates_of_one_design_with_constant_objectives(study, tmp_path):
    one = front_of(study, 1)
    path = tmp_path / "one.png"
    plot_parallel_coordinates(study, one, np.array([1]), path)
    assert_png(path)
    constant = [evaluation(study, e.codes, [0.0, 5.0, -2.0]) for e in front_of(study, 4)]
    plot_parallel_coordinates(study, constant, np.array([2, 1, 4, 3]), path)
    assert_png(path)


def test_parallel_coordinates_with_named_catalogue_entries(study, tmp_path):
    # A variable whose values are catalogue entry names, not numbers.
    shims = ("0.10mm-51CrV4", "0.25mm-51CrV4", "0.30mm-C75S")
    variables = dict(study.space.variables)
    variables["x1"] = dataclasses.replace(variables["x1"], unit="entry", values=shims)
    named = dataclasses.replace(study, space=dataclasses.replace(study.space, variables=variables))
    front = [
        evaluation(named, (code, *e.codes[1:]), e.objectives.values())
        for code, e in zip((1, 3), front_of(named, 2), strict=True)
    ]
    assert front[1].values["x1"] == "0.30mm-C75S"
    path = tmp_path / "named.png"
    plot_parallel_coordinates(named, front, np.array([1, 2]), path)
    assert_png(path)


def test_parallel_coordinates_refuses_an_empty_front(study, tmp_path):
    with pytest.raises(ValueError, match="empty"):
        plot_parallel_coordinates(study, [], np.array([], dtype=int), tmp_path / "empty.png")


def test_top_designs_write_one_figure_per_procedure(study, tmp_path):
    top = front_of(study, 3)
    reference = evaluation(study, study.reference_codes, [0.0, 0.0, 0.0])
    band = load_force_velocity_band("paper_fv_band.yaml")
    written = plot_top_designs(study, top, reference, band, tmp_path)
    assert [path.name for path in written] == [
        "top_force_velocity.png",
        "top_psd.png",
        "top_stress.png",
    ]
    for path in written:
        assert_png(path)


def test_top_designs_only_of_the_procedures_present(study, tmp_path):
    top = [
        evaluation(study, e.codes, e.objectives.values(), procedures=["nvh"])
        for e in front_of(study, 2)
    ]
    written = plot_top_designs(study, top, None, None, tmp_path)
    assert written == [tmp_path / "top_psd.png"]
    assert sorted(path.name for path in tmp_path.iterdir()) == ["top_psd.png"]
    assert plot_top_designs(study, [], None, None, tmp_path / "none") == []
