"""Studies end to end on a cheap, non-damper example: a mass on a spring and a damper.

The example's procedure and objectives are registered in-process here (the optimiser
only sees names and scores); one damping value of its design space is negative, so
every design with that code fails at run time and must be recorded as failed.
"""

from __future__ import annotations

import csv
import json
import os
import sqlite3
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from acausal import objectives as objective_registry
from acausal.cli import main
from acausal.errors import InputDataError, SchemaError, UnknownNameError
from acausal.optimise.front import pareto_columns, study_front, write_outputs
from acausal.optimise.problem import DesignProblem, make_algorithm
from acausal.optimise.runner import run_study
from acausal.optimise.store import EvaluationStore
from acausal.optimise.study import load_study
from acausal.procedures import available_procedures, register

ISOLATOR = {
    "description": "a mass on a spring and a damper to the frame, pushed by a sine force",
    "components": {
        "frame": {"type": "fixed"},
        "body": {"type": "mass", "parameters": {"m": 1.0}},
        "spring": {"type": "spring", "parameters": {"c": 1000.0}},
        "damper": {"type": "damper", "parameters": {"d": 10.0}},
        "push": {"type": "sine_force", "parameters": {"amplitude": 10.0, "frequency": 4.0}},
    },
    "connections": [
        ["frame.flange", "spring.flange_a", "damper.flange_a"],
        ["body.flange", "spring.flange_b", "damper.flange_b", "push.flange"],
    ],
    "outputs": {
        "travel": "body.flange.s",
        "spring_force": "spring.flange_b.f",
        "damper_force": "damper.flange_b.f",
    },
}
SPACE = {
    "description": "isolator parts",
    "variables": {
        "mass": {"slot": "body.m", "unit": "kg", "values": [0.5, 1.0, 2.0, 4.0]},
        # The design-space units have no N/m or N.s/m: '-' takes the values as SI.
        "stiffness": {"slot": "spring.c", "unit": "-", "values": [200, 500, 1000, 2000, 5000]},
        # Code 1 is outside the damper's bounds: those designs fail at run time.
        "damping": {"slot": "damper.d", "unit": "-", "values": [-1, 5, 20, 50, 100]},
    },
}
BUDGET = 30
CALLS = {"count": 0, "interrupt_at": None}


def design_key(parameters: dict) -> str:
    """A design's parameter overrides as one line of text (``ISOLATOR_LOG``'s lines)."""
    return json.dumps(parameters, sort_keys=True, default=float)


def transmission(model, parameters=None, stop_time=2.0) -> dict:
    """Peak travel [mm] of the mass and peak force [N] the spring and damper pass to the frame."""
    CALLS["count"] += 1
    if CALLS["interrupt_at"] is not None and CALLS["count"] >= CALLS["interrupt_at"]:
        raise KeyboardInterrupt
    # A slow simulation, so a test can kill the run part-way.
    time.sleep(float(os.environ.get("ISOLATOR_DELAY", "0")))
    # A cluster worker dies in the middle of a chunk, once (the Dask test).
    mark = os.environ.get("ISOLATOR_KILL_MARK")
    if mark and "dask" in sys.modules and not Path(mark).exists():
        from distributed import get_worker

        try:
            get_worker()
        except ValueError:
            pass  # the driver, evaluating the reference
        else:
            Path(mark).touch()
            os._exit(1)
    try:
        result = model.simulate(stop_time, parameters=parameters, sample_rate=500)
    finally:
        # Each simulation that ran to its end, failed or not, one line (the resume tests count them).
        log = os.environ.get("ISOLATOR_LOG")
        if log:
            with open(log, "a") as stream:
                stream.write(design_key(parameters) + "\n")
    force = np.asarray(result["spring_force"]) + np.asarray(result["damper_force"])
    return {
        "peak_travel_mm": 1e3 * float(np.max(np.abs(result["travel"]))),
        "peak_force_N": float(np.max(np.abs(force))),
    }


class PeakTravel:
    name = "peak_travel"
    procedures = ("transmission",)
    defaults: dict = {}

    def score(self, results, reference, settings) -> float:
        return results["transmission"]["peak_travel_mm"]


class ForceChange:
    """Signed: per cent of the reference design's transmitted force."""

    name = "force_change"
    procedures = ("transmission",)
    defaults = {"scale": 100.0}

    def score(self, results, reference, settings) -> float:
        ours, theirs = (t["transmission"]["peak_force_N"] for t in (results, reference))
        return settings["scale"] * (ours - theirs) / theirs


register("transmission", transmission)
objective_registry.register(PeakTravel())
objective_registry.register(ForceChange())


@pytest.fixture
def study_file(tmp_path):
    """The example study in ``tmp_path``: assembly, design space, reference design, study."""
    files = {
        "isolator.yaml": ISOLATOR,
        "isolator_space.yaml": SPACE,
        "isolator_reference.yaml": {
            "design_space": "isolator_space.yaml",
            "codes": {"mass": 2, "stiffness": 3, "damping": 3},
        },
        "isolator_study.yaml": {
            "assembly": "isolator.yaml",
            "design_space": "isolator_space.yaml",
            "objectives": ["peak_travel", "force_change"],
            "procedures": {"transmission": {"stop_time": 2.0}},
            "reference": "isolator_reference.yaml",
            "algorithm": {"name": "nsga2", "population": 8},
            "budget": BUDGET,
            "seed": 3,
        },
    }
    for name, content in files.items():
        (tmp_path / name).write_text(yaml.safe_dump(content, sort_keys=False))
    CALLS.update(count=0, interrupt_at=None)
    return tmp_path / "isolator_study.yaml"


def run(study_file, out, **options):
    """Run the study into ``out`` with a store there; return (study, store, run)."""
    study = load_study(study_file)
    store = EvaluationStore(out / "evaluations.sqlite")
    return study, store, run_study(study, out, store, progress=False, **options)


def test_register_a_procedure_in_process():
    assert available_procedures()["transmission"] is transmission
    with pytest.raises(ValueError, match="built-in"):
        register("fv", transmission)


def test_integer_operators_only_propose_codes_in_range():
    levels = [4, 5, 5]
    proposed = []

    def evaluator(codes):
        proposed.append(codes)
        return codes.astype(float)[:, :2], np.zeros((len(codes), 1))

    algorithm = make_algorithm("nsga2", 8)
    algorithm.setup(DesignProblem(levels, 2, evaluator), termination=("n_gen", 15), seed=1)
    while algorithm.has_next():
        algorithm.next()
    codes = np.concatenate(proposed)
    assert codes.dtype.kind == "i"
    assert np.all(codes >= 1) and np.all(codes <= np.array(levels))


def test_study_runs_within_budget_without_duplicates_and_keeps_failures_off_the_front(
    study_file, tmp_path
):
    study, store, result = run(study_file, tmp_path / "out")
    evaluations = store.evaluations(result.study_id)
    # The budget is spent exactly though it is not a multiple of the population.
    assert result.stop_reason == "budget"
    assert store.simulated_count(result.study_id) == BUDGET == len(evaluations)
    connection = sqlite3.connect(store.path)
    total, distinct = connection.execute(
        "SELECT count(*), count(DISTINCT codes) FROM evaluations"
    ).fetchone()
    assert total == distinct == BUDGET
    # Every code decodes to a catalogue entry, recorded as the catalogue writes it.
    for evaluation in evaluations:
        assert evaluation.values == {
            name: SPACE["variables"][name]["values"][code - 1]
            for name, code in zip(study.variables, evaluation.codes, strict=True)
        }
    failed = [e for e in evaluations if e.status == "failed"]
    assert failed and all(e.codes[2] == 1 for e in failed)
    assert all("outside its bounds" in e.message for e in failed)
    front = study_front(evaluations, study.objectives)
    assert front and not {e.codes for e in front} & {e.codes for e in failed}
    reference = next(e for e in evaluations if e.codes == study.reference_codes)
    assert reference.objectives["force_change"] == 0.0


def test_pareto_csv_has_exactly_the_specified_columns(study_file, tmp_path):
    out = tmp_path / "out"
    study, store, result = run(study_file, out, budget=12)
    written = write_outputs(study, store, result.study_id, out)
    # The example's procedure is none of fv, nvh, stress: no top-design figures.
    assert {path.name for path in written} == {
        "pareto.csv",
        "evaluations.csv",
        "pareto.png",
        "parallel_coordinates.png",
        "decision.json",
        "decision.md",
    }
    with (out / "pareto.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    assert list(rows[0]) == pareto_columns(study) == [
        "mass", "stiffness", "damping", "value_mass", "value_stiffness", "value_damping",
        "peak_travel", "force_change", "rank",
    ]  # fmt: skip
    assert sorted(int(row["rank"]) for row in rows) == list(range(1, len(rows) + 1))
    for row in rows:
        for name in study.variables:
            catalogue = SPACE["variables"][name]["values"]
            assert float(row[f"value_{name}"]) == catalogue[int(row[name]) - 1]


def test_resume_after_an_interruption_gives_the_uninterrupted_front(study_file, tmp_path):
    study, store, whole = run(study_file, tmp_path / "whole")
    CALLS.update(count=0, interrupt_at=20)  # in the third generation, mid-batch
    with pytest.raises(KeyboardInterrupt):
        run(study_file, tmp_path / "cut")
    assert (tmp_path / "cut" / "checkpoint.json").exists()
    CALLS["interrupt_at"] = None
    _, cut_store, resumed = run(study_file, tmp_path / "cut", resume=True)
    assert resumed.simulated == whole.simulated == BUDGET
    assert 0 < resumed.simulated_now < BUDGET

    def codes(store, run):
        return [e.codes for e in store.evaluations(run.study_id)]

    assert sorted(codes(cut_store, resumed)) == sorted(codes(store, whole))
    fronts = [
        sorted(e.codes for e in study_front(s.evaluations(r.study_id), study.objectives))
        for s, r in ((store, whole), (cut_store, resumed))
    ]
    assert fronts[0] == fronts[1]


@pytest.mark.parametrize("algorithm", ["nsga2", "sms-emoa"])
def test_raising_the_budget_on_resume_continues_the_same_search(study_file, tmp_path, algorithm):
    study_file.write_text(study_file.read_text().replace("name: nsga2", f"name: {algorithm}"))
    _, store, straight = run(study_file, tmp_path / "straight", budget=20)
    run(study_file, tmp_path / "raised", budget=12)
    _, raised_store, raised = run(study_file, tmp_path / "raised", budget=20, resume=True)
    assert raised.simulated_now == 8
    assert [e.codes for e in raised_store.evaluations(raised.study_id)] == [
        e.codes for e in store.evaluations(straight.study_id)
    ]


def test_resume_without_checkpoint_warm_starts_from_the_store(study_file, tmp_path):
    out = tmp_path / "out"
    _, store, first = run(study_file, out, budget=12)
    (out / "checkpoint.json").unlink()
    _, store, second = run(study_file, out, budget=20, resume=True)
    # The stored designs start the search as evaluated: none is simulated again.
    assert second.simulated == 20 and second.simulated_now == 8
    assert len({e.codes for e in store.evaluations(second.study_id)}) == 20


def test_workers_evaluate_the_same_designs_as_one_process(study_file, tmp_path):
    _, store, alone = run(study_file, tmp_path / "alone", budget=16)
    _, pooled_store, pooled = run(study_file, tmp_path / "pooled", budget=16, workers=2)
    results = [
        {e.codes: e.objectives for e in s.evaluations(r.study_id)}
        for s, r in ((store, alone), (pooled_store, pooled))
    ]
    assert results[0] == results[1]
    workers = {e.worker for e in pooled_store.evaluations(pooled.study_id)}
    assert len(workers) >= 2  # the reference in the driver, the others in the pool


def test_a_search_that_finds_nothing_new_stops_before_a_budget_beyond_the_space(
    study_file, tmp_path
):
    study, store, result = run(study_file, tmp_path / "out", budget=1000)
    assert result.stop_reason == "stalled"
    assert result.simulated == len(store.evaluations(result.study_id)) <= study.space.size


def test_a_second_study_reuses_the_store_without_counting_it(study_file, tmp_path):
    out = tmp_path / "out"
    run(study_file, out, budget=12)
    twin = study_file.with_name("twin.yaml")
    twin.write_text(study_file.read_text())
    _, store, second = run(twin, out, budget=12)
    assert store.reused_count(second.study_id) > 0
    assert store.simulated_count(second.study_id) == 12


def test_settings_hash_follows_procedure_options(study_file):
    study = load_study(study_file)
    text = study_file.read_text().replace("stop_time: 2.0", "stop_time: 1.0")
    study_file.write_text(text)
    assert load_study(study_file).settings_hash() != study.settings_hash()


def test_fixed_parameters_may_not_set_a_design_slot(study_file):
    with pytest.raises(InputDataError, match="slot of design variable 'mass'"):
        load_study(study_file, {"body.m": 3.0})


def test_optimize_command_end_to_end(study_file, tmp_path, capsys):
    out = tmp_path / "cli"
    assert main(["optimise", str(study_file), "--budget", "14", "--out", str(out)]) == 0
    summary = capsys.readouterr().out
    assert "14 designs simulated" in summary
    for name in ("pareto.csv", "evaluations.csv", "pareto.png", "checkpoint.json"):
        assert (out / name).exists()
    with (out / "evaluations.csv").open() as stream:
        assert len(list(csv.DictReader(stream))) == 14
    assert (
        main(["optimize", str(study_file), "--out", str(out), "--dask", "tcp://127.0.0.1:9"]) == 1
    )
    assert "no Dask scheduler answered" in capsys.readouterr().err


def test_a_study_runs_on_a_loopback_dask_cluster(study_file, tmp_path, monkeypatch):
    _, store, alone = run(study_file, tmp_path / "alone", budget=16)
    # Workers started after this see a kill order: the first design a worker
    # process simulates kills it, once (the mark file says it happened).
    mark = tmp_path / "killed"
    monkeypatch.setenv("ISOLATOR_KILL_MARK", str(mark))
    distributed = pytest.importorskip("distributed")
    # The workers compile into a cache of their own, as on another machine.
    worker_cache = tmp_path / "worker-cache"
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        env={"ACAUSAL_CACHE_DIR": str(worker_cache)},
    ) as cluster:
        _, cluster_store, clustered = run(
            study_file, tmp_path / "cluster", budget=16, dask=cluster.scheduler_address
        )
    assert mark.exists(), "no worker was killed: the retry was not exercised"
    assert list(worker_cache.glob("models/model_*.py")), (
        "the workers did not compile for themselves"
    )
    results = [
        {e.codes: e.objectives for e in s.evaluations(r.study_id)}
        for s, r in ((store, alone), (cluster_store, clustered))
    ]
    assert results[0] == results[1]  # same designs, same scores, none lost or repeated
    assert cluster_store.simulated_count(clustered.study_id) == 16
    workers = {e.worker for e in cluster_store.evaluations(clustered.study_id)}
    assert len(workers) >= 2  # the reference in the driver, the others on the cluster


def test_paper_study_file_reads(tmp_path):
    study = load_study("studies/paper.yaml")
    assert (study.objectives, study.algorithm, study.population, study.budget, study.seed) == (
        ("eps_DF", "eps_PSD", "eps_S"), "nsga2", 40, 200, 1,
    )  # fmt: skip
    assert study.reference_codes == (4, 4, 4, 2, 2, 8, 5, 5, 5, 6, 2, 2)
    assert set(study.procedures) <= set(available_procedures())


@pytest.mark.slow
def test_paper_study_runs_on_a_small_budget(tmp_path):
    out = tmp_path / "paper"
    assert main(["optimize", "studies/paper.yaml", "--budget", "4", "--out", str(out)]) == 0
    with EvaluationStore(out / "evaluations.sqlite") as store:
        (study_id,) = {
            row[0]
            for row in sqlite3.connect(store.path).execute("SELECT study FROM study_evaluations")
        }
        evaluations = store.evaluations(study_id)
        assert store.simulated_count(study_id) == len(evaluations) == 4
    reference = evaluations[0]
    assert reference.codes == (4, 4, 4, 2, 2, 8, 5, 5, 5, 6, 2, 2)
    assert reference.objectives["eps_PSD"] == reference.objectives["eps_S"] == 0.0
    with (out / "pareto.csv").open() as stream:
        header = next(csv.reader(stream))
    names = [f"x{i}" for i in range(1, 13)]
    assert header == [*names, *(f"value_{n}" for n in names), "eps_DF", "eps_PSD", "eps_S", "rank"]
    for name in ("top_force_velocity.png", "top_psd.png", "top_stress.png", "decision.md"):
        assert (out / name).stat().st_size > 0, name


def test_study_errors_name_the_file_and_line(study_file):
    study_file.write_text(study_file.read_text().replace("name: nsga2", "name: nsga3"))
    with pytest.raises(UnknownNameError, match=r"isolator_study\.yaml:\d+: no algorithm 'nsga3'"):
        load_study(study_file)
    study_file.write_text(study_file.read_text().replace("transmission:", "fv:"))
    with pytest.raises(SchemaError, match=r":\d+: objective 'peak_travel' reads the procedure"):
        load_study(study_file)


def test_sms_emoa_runs_the_same_study(study_file, tmp_path):
    study_file.write_text(study_file.read_text().replace("name: nsga2", "name: sms-emoa"))
    study, store, result = run(study_file, tmp_path / "out", budget=20)
    assert study.algorithm == "sms-emoa"
    assert result.simulated == 20 == len(store.evaluations(result.study_id))


def test_a_free_list_searches_a_sub_space_at_the_reference_codes(study_file, tmp_path):
    text = study_file.read_text() + "free: [stiffness, damping]\n"
    study_file.write_text(text)
    study, store, result = run(study_file, tmp_path / "out", budget=10)
    assert study.variables == ["stiffness", "damping"] and study.fixed_codes == {"mass": 2}
    assert study.reference_codes == (3, 3)
    assert study.overrides((1, 2))["body.m"] == 1.0  # the reference's mass, code 2
    evaluations = store.evaluations(result.study_id)
    assert len(evaluations) == 10 and all(len(e.codes) == 2 for e in evaluations)
    assert all(set(e.values) == {"stiffness", "damping"} for e in evaluations)
    # A sub-space is a study of its own: its evaluations are never mistaken for the full space's.
    study_file.write_text(text.replace("free: [stiffness, damping]\n", ""))
    assert load_study(study_file).settings_hash() != study.settings_hash()


@pytest.mark.parametrize(
    ("addition", "words"),
    [
        ("free: [stifness]\n", ["no design variable 'stifness'", "did you mean 'stiffness'"]),
        ("free: []\n", ["'free' is empty"]),
        (
            "free: [mass]\ndecision: {reference: design other.yaml}\n",
            ["differs from the reference in stiffness", "add them to 'free'"],
        ),
    ],
)
def test_bad_free_lists_name_the_study_line(study_file, addition, words):
    other = {
        "design_space": "isolator_space.yaml",
        "codes": {"mass": 1, "stiffness": 1, "damping": 3},
    }
    study_file.with_name("other.yaml").write_text(yaml.safe_dump(other))
    study_file.write_text(study_file.read_text() + addition)
    with pytest.raises((SchemaError, UnknownNameError)) as caught:
        load_study(study_file)
    assert caught.value.location.file == str(study_file) and caught.value.location.line
    for word in words:
        assert word in str(caught.value)


def test_free_needs_a_reference(study_file):
    lines = [
        line for line in study_file.read_text().splitlines() if not line.startswith("reference")
    ]
    study_file.write_text("\n".join(lines) + "\nfree: [mass]\n")
    with pytest.raises(SchemaError, match="has no reference"):
        load_study(study_file)


@pytest.mark.slow
def test_twin_tube_study_from_the_catalogues_runs_on_a_small_budget(tmp_path):
    out = tmp_path / "twintube"
    assert main(["optimize", "studies/twintube.yaml", "--budget", "3", "--out", str(out)]) == 0
    with (out / "evaluations.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == 3
    reference = rows[0]  # evaluated first
    assert reference["value_rebound_shim"] == "0.25mm-51CrV4"
    assert reference["value_top_mount"] == "TM-standard"
    assert float(reference["eps_PSD"]) == float(reference["eps_S"]) == 0.0
    assert (out / "decision.md").exists() and (out / "top_force_velocity.png").exists()
