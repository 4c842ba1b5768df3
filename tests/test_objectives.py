"""The objectives: eps_DF, eps_PSD, eps_S as the issue defines them, and the plugin registry."""

from __future__ import annotations

import math
from importlib.metadata import EntryPoint
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

import acausal
from acausal import objectives
from acausal.errors import InputDataError, UnknownNameError
from acausal.objectives import (
    DEFAULT_OBJECTIVES,
    available_objectives,
    default_settings,
    get_objective,
    register,
    score_design,
)
from acausal.objectives.band import load_force_velocity_band

REPOSITORY = Path(__file__).resolve().parent.parent
PAPER_BAND = load_force_velocity_band("paper_fv_band.yaml")
VELOCITIES = list(PAPER_BAND.velocities)
FREQUENCIES = list(range(70, 401, 10))


def fv_table(forces: dict[tuple[float, str], float], velocities=VELOCITIES) -> dict:
    """An fv JSON table with the given ``{(velocity, direction): force}``."""
    return {
        "velocity": list(velocities),
        "rebound": [forces[(v, "rebound")] for v in velocities],
        "compression": [forces[(v, "compression")] for v in velocities],
    }


def nominal_forces(band=PAPER_BAND) -> dict[tuple[float, str], float]:
    return {(p.velocity, p.direction): p.nominal for p in band.points}


def eps_df(forces, band=PAPER_BAND, **settings) -> float:
    return score_design({"fv": fv_table(forces)}, None, ["eps_DF"], {"band": band, **settings})[
        "eps_DF"
    ]


def nvh_table(levels) -> dict:
    return {"frequency": FREQUENCIES, "psd_dB": list(levels)}


def stress_table(rebound, compression) -> dict:
    return {"velocity": [1.5, 2.0, 2.5], "rebound_MPa": rebound, "compression_MPa": compression}


@pytest.fixture
def band_40N(tmp_path) -> Path:
    """The paper's velocities, every point 40 N wide around a nominal of 100·v + 200 N."""
    lines = ["description: a test band", "points:"]
    for direction in ("rebound", "compression"):
        for v in VELOCITIES:
            nominal = 100.0 * v + 200.0
            lines.append(
                f"  - {{velocity: {v}, direction: {direction}, "
                f"min: {nominal - 20}, nominal: {nominal}, max: {nominal + 20}}}"
            )
    path = tmp_path / "band.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


# -- eps_DF -----------------------------------------------------------------------


def test_eps_df_is_zero_inside_the_band_edges_included():
    assert eps_df(nominal_forces()) == 0.0
    edges = {(p.velocity, p.direction): p.maximum for p in PAPER_BAND.points}
    assert eps_df(edges) == 0.0
    edges = {(p.velocity, p.direction): p.minimum for p in PAPER_BAND.points}
    assert eps_df(edges) == 0.0


def test_eps_df_hand_computed_outside_a_40N_band(band_40N):
    band = load_force_velocity_band(band_40N)
    forces = nominal_forces(band)
    forces[(0.52, "rebound")] = 100.0 * 0.52 + 200.0 + 20.0 + 10.0  # 10 N above max
    assert eps_df(forces, band_40N) == pytest.approx(100.0 / 12.0 * 0.25, rel=1e-12)
    forces[(1.05, "compression")] = 100.0 * 1.05 + 200.0 - 20.0 - 20.0  # 20 N below min
    assert eps_df(forces, band_40N) == pytest.approx(100.0 / 12.0 * (0.25 + 0.5), rel=1e-12)
    # The paper's alpha: (distance / width)^alpha per point.
    assert eps_df(forces, band_40N, alpha=2.0) == pytest.approx(
        100.0 / 12.0 * (0.25**2 + 0.5**2), rel=1e-12
    )


def test_eps_df_default_band_is_the_papers():
    forces = nominal_forces()
    forces[(0.13, "rebound")] = 230.0  # 10 N above 220 N on a 40 N wide band
    table = {"fv": fv_table(forces)}
    assert score_design(table, None, ["eps_DF"])["eps_DF"] == pytest.approx(100.0 / 12 * 0.25)


def test_eps_df_ignores_table_points_the_band_does_not_have():
    forces = nominal_forces()
    forces.update({(2.0, "rebound"): 1e6, (2.0, "compression"): 1e6})
    assert score_design({"fv": fv_table(forces, [*VELOCITIES, 2.0])}, None, ["eps_DF"]) == {
        "eps_DF": 0.0
    }


def test_eps_df_names_a_band_velocity_missing_from_the_fv_table():
    forces = nominal_forces()
    with pytest.raises(InputDataError, match=r"no point at 1\.57 m/s") as raised:
        score_design({"fv": fv_table(forces, VELOCITIES[:-1])}, None, ["eps_DF"])
    assert "velocities=" in raised.value.hint


@given(
    forces=st.lists(
        st.floats(min_value=0.0, max_value=5000.0, allow_nan=False), min_size=12, max_size=12
    )
)
def test_eps_df_is_never_negative(forces):
    keys = [(p.velocity, p.direction) for p in PAPER_BAND.points]
    assert eps_df(dict(zip(keys, forces, strict=True))) >= 0.0


@given(
    point=st.integers(0, 11),
    above=st.booleans(),
    distances=st.lists(
        st.floats(min_value=0.0, max_value=1000.0, allow_nan=False), min_size=2, max_size=2
    ),
)
def test_eps_df_grows_with_the_distance_outside_the_band(point, above, distances):
    near, far = sorted(distances)
    band_point = PAPER_BAND.points[point]
    key = (band_point.velocity, band_point.direction)
    scores = []
    for distance in (near, far):
        forces = nominal_forces()
        forces[key] = band_point.maximum + distance if above else band_point.minimum - distance
        scores.append(eps_df(forces))
    assert 0.0 <= scores[0] <= scores[1]
    width = band_point.maximum - band_point.minimum
    assert scores[1] == pytest.approx(100.0 / 12.0 * far / width, rel=1e-9, abs=1e-12)


# -- eps_PSD and eps_S -------------------------------------------------------------


def test_eps_psd_is_signed_and_zero_against_itself():
    reference = {"nvh": nvh_table([-20.0 + 0.1 * i for i in range(34)])}
    levels = reference["nvh"]["psd_dB"]
    score = score_design
    assert score(reference, reference, ["eps_PSD"]) == {"eps_PSD": 0.0}
    louder = {"nvh": nvh_table([a + 1.0 for a in levels])}
    quieter = {"nvh": nvh_table([a - 1.0 for a in levels])}
    assert score(louder, reference, ["eps_PSD"])["eps_PSD"] == pytest.approx(50.0)
    assert score(quieter, reference, ["eps_PSD"])["eps_PSD"] == pytest.approx(-50.0)
    one_peak = {
        "nvh": nvh_table([a + 4.0 * (f == 120) for a, f in zip(levels, FREQUENCIES, strict=True)])
    }
    assert score(one_peak, reference, ["eps_PSD"])["eps_PSD"] == pytest.approx(100.0 / 34 * 2)
    # The paper's sgn(d)·|d|^alpha keeps the sign for any alpha.
    assert score(quieter, reference, ["eps_PSD"], {"alpha": 2.0})["eps_PSD"] == pytest.approx(-25)


def test_eps_psd_scores_only_the_frequency_range():
    reference = {"nvh": nvh_table([0.0] * 34)}
    design = {"nvh": nvh_table([2.0 * (f <= 100) for f in FREQUENCIES])}  # 70-100 Hz: +2 dB
    settings = {"frequency_range_Hz": (70, 100)}
    assert score_design(design, reference, ["eps_PSD"], settings)["eps_PSD"] == pytest.approx(100)
    settings = {"frequency_range_Hz": (110, 400)}
    assert score_design(design, reference, ["eps_PSD"], settings)["eps_PSD"] == 0.0


def test_eps_psd_refuses_tables_at_different_frequencies():
    reference = {"nvh": nvh_table([0.0] * 34)}
    design = {"nvh": {"frequency": FREQUENCIES[:-1], "psd_dB": [0.0] * 33}}
    with pytest.raises(InputDataError, match="the reference's at"):
        score_design(design, reference, ["eps_PSD"])


def test_eps_s_is_signed_and_zero_against_itself():
    reference = {"stress": stress_table([400.0, 500.0, 600.0], [350.0, 450.0, 500.0])}
    assert score_design(reference, reference, ["eps_S"]) == {"eps_S": 0.0}
    one_lower = {"stress": stress_table([400.0, 500.0, 540.0], [350.0, 450.0, 500.0])}
    assert score_design(one_lower, reference, ["eps_S"])["eps_S"] == pytest.approx(-100.0)


@given(
    offset=st.floats(min_value=-500.0, max_value=500.0, allow_nan=False),
    stresses=st.lists(
        st.floats(min_value=0.0, max_value=1000.0, allow_nan=False), min_size=6, max_size=6
    ),
)
def test_eps_s_scales_exactly_with_a_stress_offset(offset, stresses):
    reference = {"stress": stress_table(stresses[:3], stresses[3:])}
    shifted = {
        "stress": stress_table(
            [s + offset for s in stresses[:3]], [s + offset for s in stresses[3:]]
        )
    }
    # 100/6 · 6 · offset / 10 MPa
    expected = 10.0 * offset
    score = score_design(shifted, reference, ["eps_S"])["eps_S"]
    assert score == pytest.approx(expected, rel=1e-9, abs=1e-9)
    tolerance = {"stress_tolerance_MPa": 20.0}
    assert score_design(shifted, reference, ["eps_S"], tolerance)["eps_S"] == pytest.approx(
        expected / 2, rel=1e-9, abs=1e-9
    )


# -- registry and errors ------------------------------------------------------------


class PeakRebound:
    """A user's objective: the largest rebound force in kN."""

    name = "peak_rebound_kN"
    procedures = ("fv",)
    defaults = {"scale_N": 1000.0}

    def score(self, results, reference, settings):
        return max(results["fv"]["rebound"]) / settings["scale_N"]


@pytest.fixture
def empty_registry(monkeypatch):
    monkeypatch.setattr(objectives.OBJECTIVES, "in_process", {})


def test_an_objective_registered_in_process_is_scored_with_the_built_ins(empty_registry):
    register(PeakRebound())
    assert "peak_rebound_kN" in available_objectives()
    results = {"fv": fv_table(nominal_forces())}
    names = [*DEFAULT_OBJECTIVES[:1], "peak_rebound_kN"]
    assert score_design(results, None, names) == {"eps_DF": 0.0, "peak_rebound_kN": 1.152}
    assert score_design(results, None, ["peak_rebound_kN"], {"scale_N": 1.0}) == {
        "peak_rebound_kN": 1152.0
    }
    with pytest.raises(ValueError, match="built-in"):
        register(objectives.ForceConformity())


def test_an_entry_point_objective_is_found_and_a_class_instantiated(monkeypatch):
    found = [
        EntryPoint("conformity_copy", "acausal.objectives:ForceConformity", "x"),
        EntryPoint("broken", "no_such_package.module:Objective", "x"),
    ]
    monkeypatch.setattr(objectives.OBJECTIVES, "entry_points", lambda: {e.name: e for e in found})
    assert isinstance(available_objectives()["conformity_copy"], EntryPoint)
    results = {"fv": fv_table(nominal_forces())}
    assert score_design(results, None, ["conformity_copy"]) == {"conformity_copy": 0.0}
    with pytest.raises(UnknownNameError, match="cannot be loaded"):
        get_objective("broken")


def test_unknown_objectives_and_settings_suggest_the_known_ones():
    with pytest.raises(UnknownNameError) as raised:
        score_design({}, None, ["eps_DG"])
    assert "eps_DF" in raised.value.hint
    with pytest.raises(UnknownNameError) as raised:
        score_design({"fv": fv_table(nominal_forces())}, None, ["eps_DF"], {"alhpa": 2})
    assert "alpha" in raised.value.hint


def test_missing_procedure_tables_are_named():
    with pytest.raises(InputDataError, match="needs the design's 'nvh' table") as raised:
        score_design({"fv": {}}, None, ["eps_PSD"])
    assert "run_procedure" in raised.value.hint
    with pytest.raises(InputDataError, match="needs the reference's 'stress' table"):
        score_design({"stress": stress_table([1.0] * 3, [1.0] * 3)}, None, ["eps_S"])


def test_default_settings_are_documented_values():
    assert default_settings() == {
        "band": "paper_fv_band.yaml",
        "alpha": 1.0,
        "psd_tolerance_dB": 2.0,
        "frequency_range_Hz": (70.0, 400.0),
        "stress_tolerance_MPa": 10.0,
    }


# -- the real model ----------------------------------------------------------------


def test_paper_case2_scores_zero_against_itself_on_the_real_model():
    model = acausal.load(REPOSITORY / "assemblies" / "monotube_on_rig.yaml").compile()
    design = REPOSITORY / "catalogs" / "paper_case2.yaml"
    options = {"fv": {}, "nvh": {"duration": 6.0}, "stress": {}}
    results = {
        name: acausal.run_procedure(model, name, design=design, **extra)
        for name, extra in options.items()
    }
    scores = score_design(results, results)
    print(f"case 2: {scores}")
    assert scores["eps_PSD"] == 0.0
    assert scores["eps_S"] == 0.0
    assert math.isfinite(scores["eps_DF"]) and scores["eps_DF"] >= 0.0
