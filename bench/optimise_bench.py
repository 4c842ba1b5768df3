"""Designs per second of the paper's study on one and two local workers, cache hits apart.

Each configuration runs the paper's study (assemblies/studies/paper.yaml, its seed)
for the same budget into a store of its own, so each simulates the same designs;
the model is compiled once beforehand into a temporary cache (reported apart),
so the workers only load it. A last run of a copy of the study on the first
store finds every design there (looked up in one query, linked in one
transaction): its rate is the cost of a cache hit. The
paper-scale wall time (``--paper-budget`` designs) is extrapolated from the
fastest rate. Run: ``python bench/optimise_bench.py [--budget 40]``.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

ROOT = Path(__file__).resolve().parent.parent
STUDY = ROOT / "assemblies" / "studies" / "paper.yaml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=int, default=40, help="designs simulated per run")
    parser.add_argument("--paper-budget", type=int, default=10000)
    arguments = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        os.environ["ACAUSAL_CACHE_DIR"] = str(Path(folder) / "cache")
        from acausal import load
        from acausal.optimise.evaluator import EvaluatorSpec
        from acausal.optimise.runner import GenerationEvaluator, run_study
        from acausal.optimise.store import EvaluationStore
        from acausal.optimise.study import load_study

        started = time.perf_counter()
        load(STUDY.parent / "../monotube_on_rig.yaml").compile()
        compile_seconds = time.perf_counter() - started
        study = load_study(STUDY)
        rows, study_ids = [], []
        for label, workers in (("1 worker", 1), ("2 workers", 2)):
            out = Path(folder) / label.replace(" ", "_")
            with EvaluationStore(out / "evaluations.sqlite") as store:
                run = run_study(study, out, store, workers, arguments.budget, progress=False)
            rows.append((label, run.simulated_now, run.hits, run.seconds))
            study_ids.append(run.study_id)
        # The same designs for another study on the first store: every one a hit.
        with EvaluationStore(Path(folder) / "1_worker" / "evaluations.sqlite") as store:
            stored = store.evaluations(study_ids[0])
            spec = EvaluatorSpec(study, stored[0].model_hash, stored[0].settings_hash)
            generation = GenerationEvaluator(study, store, "again", spec, _never, None)
            started = time.perf_counter()
            generation.evaluations([e.codes for e in stored])
            rows.append(("cache hits", 0, generation.hits, time.perf_counter() - started))
    print(
        f"compile (cold cache): {compile_seconds:.1f} s; budget {arguments.budget} designs per run"
    )
    print()
    print("| run | simulated | cache hits | wall [s] | designs/s | speed-up vs 1 worker |")
    print("|---|---:|---:|---:|---:|---:|")
    baseline = rows[0][1] / rows[0][3]
    for label, simulated, hits, seconds in rows:
        rate = (simulated or hits) / seconds
        speedup = f"{rate / baseline:.2f}" if simulated else "-"
        print(f"| {label} | {simulated} | {hits} | {seconds:.2f} | {rate:.2f} | {speedup} |")
    best = max(simulated / seconds for _, simulated, _, seconds in rows[:2])
    hours = arguments.paper_budget / best / 3600
    print()
    print(
        f"paper scale ({arguments.paper_budget} designs) at {best:.2f} designs/s: "
        f"{hours:.1f} h on this machine"
    )


def _never(designs):
    raise AssertionError(f"{len(designs)} designs were not found in the store")


if __name__ == "__main__":
    main()
