"""The blind-validation benchmark's bookkeeping: rates, the frozen threshold, the criteria.

No model runs: the runs are what :func:`bench.monotube_validation.one_run` keeps.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from bench import monotube_validation as validation
from bench.rates import null_threshold, rate, wilson


def test_wilson_intervals_match_the_published_values():
    # Newcombe (1998), Table I: 0/10 → [0, 0.2775], 5/10 → [0.2366, 0.7634].
    assert wilson(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert wilson(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert all(math.isnan(v) for v in wilson(0, 0))
    assert rate(19, 20).startswith("19/20 [0.76")


def test_the_null_threshold_is_the_95_percent_point_and_never_negative():
    gains = [float(g) for g in range(1, 21)]  # 20 runs: the 19th largest ends the 95 %
    assert null_threshold(gains) == 19.0
    assert null_threshold([-math.inf, -5.0, -1.0]) == 0.0
    assert null_threshold([]) == 0.0


def _run(scenario, accepted, status="explained", ranking=(), fitted=None, out_of_spec=(), **extra):
    return {
        "effect": scenario,
        "class": "-" if scenario == "null" else "medium",
        "verdict": {"status": status, "accepted": list(accepted), "out_of_spec": list(out_of_spec)},
        "ranking": list(ranking),
        "fitted": fitted or {},
        "magnitudes": {},
        "gap_before": 3.0,
        "gap_after": 1.5,
        "gap_true_model": 1.0,
        "seconds": 60.0,
        "seed": 0,
        "index": 0,
        "acceptance_threshold": 2.0,
        **extra,
    }


def test_each_scenario_is_judged_by_its_own_criterion():
    assert validation.correct(_run("null", [], "no_effect_needed"))
    assert not validation.correct(_run("null", ["friction"]))
    assert validation.correct(_run("friction", ["friction", "thermal"]))
    assert not validation.correct(_run("friction", ["thermal", "friction"]))
    # A pair: the exact set, in either order; both among the three best-ranked.
    pair = _run("friction+thermal", ["thermal", "friction"], ranking=["thermal", "x", "friction"])
    assert validation.correct(pair) and validation.in_top3(pair)
    assert not validation.correct(_run("friction+thermal", ["friction"]))
    # Outside the library: flagged unexplained; beyond spec: a tolerance, not physics.
    assert validation.correct(_run("piston_bypass", [], "unexplained"))
    assert not validation.correct(_run("piston_bypass", ["aeration"], "partly_explained"))
    shims = validation.BEYOND_SPEC_PATH
    assert validation.correct(_run("beyond_spec", [], "tolerance_out_of_spec", out_of_spec=[shims]))
    # Another tolerance named is not the one beyond spec; a null's tolerance out of spec is false.
    other = "damper.rebound_valve.bleed_area"
    assert not validation.correct(
        _run("beyond_spec", [], "tolerance_out_of_spec", out_of_spec=[other])
    )
    assert not validation.correct(_run("null", [], "tolerance_out_of_spec", out_of_spec=[other]))
    assert validation.in_top3(_run("beyond_spec", [])) is None


def test_the_recovered_parameter_error_is_taken_on_correct_hits_only():
    fitted = {"friction": {"parameters": {"friction.coulomb": 55.0}, "delta_nll": 9.0}}
    hit = _run("friction", ["friction"], fitted=fitted, magnitudes={"friction": 50.0})
    assert validation.parameter_error(hit) == pytest.approx(0.1)
    miss = _run("friction", ["thermal"], fitted=fitted, magnitudes={"friction": 50.0})
    assert validation.parameter_error(miss) is None
    # (3.0 − 1.5)/(3.0 − 1.0): three quarters of what the true model closes.
    assert validation.shrink_efficiency(hit) == pytest.approx(0.75)


def test_tau_is_frozen_from_the_first_half_of_the_null_runs_only():
    def null(index, gain, passes=True):
        fitted = {"thermal": {"evidence": gain, "passes_other_rules": passes, "parameters": {}}}
        return _run("null", [], "no_effect_needed", fitted=fitted, index=index)

    runs = [null(0, 1.5), null(1, 4.0, passes=False), null(2, 50.0), null(3, 60.0)]
    # A candidate that fails another rule would not be credited at any τ: not counted.
    assert validation.best_gain(runs[1]) == -math.inf
    assert validation.frozen_threshold(runs, 4) == 1.5
    assert validation.frozen_threshold(runs[:1], 4) is None  # the first half is not in yet
    table = validation.summary(runs, 4)
    assert "τ frozen from the first 2 null runs' best held-out evidence: 1.50" in table
    assert "| null (freezes τ) |" in table and "| null (tests τ) |" in table


def test_the_repeat_spread_moves_the_psd_read_out_by_the_declared_figure():
    # On white noise, as the generator applies it to a record: the read-out levels move by
    # the set's declared psd_dB (RMS over bands and repeats), on average not at all, and
    # the record keeps its length and stays real.
    from acausal.procedures.nvh import psd_read_out

    rate = validation.SAMPLE_RATE
    record = np.random.default_rng(0).normal(size=int(5 * rate) + 1)
    level = psd_read_out(record, rate)
    moved = np.array(
        [
            psd_read_out(validation.repeat_spread(record, rate, np.random.default_rng(k)), rate)
            - level
            for k in range(1, 41)
        ]
    )
    assert np.sqrt(np.mean(moved**2)) == pytest.approx(validation.PSD_REPEAT_SPREAD, rel=0.1)
    assert abs(np.mean(moved)) < 0.15
    assert validation.repeat_spread(record, rate, np.random.default_rng(1)).shape == record.shape


def test_a_pair_hides_both_generators_in_one_tree():
    tree, overrides, _ = validation.generator_tree({"friction": 40.0, "mount_hysteresis": 20.0})
    assert {"hidden_seal", "hidden_mount_friction"} <= set(tree["components"])
    assert overrides["hidden_seal.coulomb"] == 40.0
    assert overrides["hidden_mount_friction.coulomb"] == 20.0
    assert validation.hidden("friction+mount_hysteresis") == ("friction", "mount_hysteresis")
    jobs = validation.frozen_jobs(runs=20, null_runs=120)
    assert len(jobs) == 120 + 20 * (3 * len(validation.LIBRARY_EFFECTS) + 6 + 1 + 1)
    assert jobs[:60] == [("null", "-", i) for i in range(60)]


def _fake_one_run(scenario, magnitude_class, magnitudes, alone, seed, folder, workers, tau):
    """What one_run returns, without a model: the plumbing is under test."""
    run = _run(scenario, [], "no_effect_needed", seed=seed, acceptance_threshold=tau)
    run["class"] = magnitude_class
    return run, {"verdict": run["verdict"], "workers": workers}


def test_the_benchmark_runs_on_a_dask_cluster_records_each_run_once_and_resumes(
    tmp_path, monkeypatch
):
    distributed = pytest.importorskip("distributed")
    monkeypatch.setattr(validation, "one_run", _fake_one_run)
    monkeypatch.setattr(validation, "scenario_magnitudes", lambda *args: ({}, 0.0))
    jobs = [("null", "-", index) for index in range(3)]
    with distributed.LocalCluster(n_workers=1, processes=False, dashboard_address=None) as local:
        client = validation.cluster(local.scheduler_address)
        benchmark = validation.Benchmark(tmp_path, base_seed=0)
        benchmark.execute(jobs, 7.5, workers=2, client=client)
        client.close()
    assert sorted(r["index"] for r in benchmark.runs) == [0, 1, 2]
    assert {r["acceptance_threshold"] for r in benchmark.runs} == {7.5}
    # On a worker a run gets one process; each report is kept in the run's folder.
    folder = tmp_path / f"null_-_{benchmark.runs[0]['seed']}"
    assert '"workers": 1' in (folder / "diagnosis.json").read_text()
    # Resumed from runs.json: nothing is run again.
    again = validation.Benchmark(tmp_path, base_seed=0)
    assert len(again.runs) == 3 and again.pending(jobs) == []
