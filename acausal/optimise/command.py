"""``acausal optimize STUDY`` (also ``optimise``): run a study, write its front and evaluations.

Writes to ``--out`` (default ``out/<study name>``): ``pareto.csv``, ``evaluations.csv``,
``decision.json``, ``decision.md``, the figures (``pareto.png``, ``parallel_coordinates.png``,
``top_*.png``) and ``checkpoint.pkl``; the store is ``--db`` (default
``<out>/evaluations.sqlite``; give several studies one file to share their
evaluations). A progress bar goes to stderr, a summary to stdout.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def add_optimize_parser(commands) -> None:
    """Register the ``optimize`` subcommand (alias ``optimise``) on the ``acausal`` subparsers."""
    optimize = commands.add_parser(
        "optimize", aliases=["optimise"], help="search a design space for the Pareto front"
    )
    optimize.add_argument("study", help="study YAML (e.g. assemblies/studies/paper.yaml)")
    optimize.add_argument(
        "--budget", type=int, help="unique designs to simulate (default: the study's)"
    )
    optimize.add_argument("--workers", type=int, default=1, help="local worker processes")
    optimize.add_argument(
        "--dask",
        metavar="ADDRESS",
        help="evaluate on the Dask scheduler at ADDRESS (tcp://HOST:8786)",
    )
    optimize.add_argument("--db", help="evaluation store (default: OUT/evaluations.sqlite)")
    optimize.add_argument(
        "--resume", action="store_true", help="continue from OUT/checkpoint.pkl, or from the store"
    )
    optimize.add_argument("--set-file", help="YAML mapping {parameter path: value in SI}, fixed")
    optimize.add_argument("--out", help="output folder (default: out/STUDY_NAME)")
    optimize.set_defaults(handler=run_optimize_command)


def run_optimize_command(arguments) -> int:
    """Run ``arguments.study``; returns the exit status."""
    from acausal.cli import _parameters
    from acausal.optimise.front import study_front, write_outputs
    from acausal.optimise.runner import run_study
    from acausal.optimise.store import EvaluationStore
    from acausal.optimise.study import load_study

    # The same reading of --set-file as `acausal simulate`; no design, no --set here.
    fixed = _parameters(argparse.Namespace(design=None, set_file=arguments.set_file, set=[]), None)
    study = load_study(arguments.study, fixed)
    out = Path(arguments.out or Path("out") / study.name)
    with EvaluationStore(arguments.db or out / "evaluations.sqlite") as store:
        run = run_study(
            study,
            out,
            store,
            arguments.workers,
            arguments.budget,
            arguments.resume,
            dask=arguments.dask,
        )
        written = write_outputs(study, store, run.study_id, out)
        front = study_front(store.evaluations(run.study_id), study.objectives)
        failed = sum(e.status == "failed" for e in store.evaluations(run.study_id))
    print(
        f"{study.name}: {run.simulated} designs simulated for the study ({run.simulated_now} now, "
        f"{failed} failed), {run.hits} cache hits, {run.generations} generations, "
        f"front of {len(front)}, stopped by {run.stop_reason}, {run.seconds:.1f} s"
    )
    decision = out / "decision.json"
    if decision in written:
        best = json.loads(decision.read_text())["ranking"][0]
        values = ", ".join(f"{name} {value}" for name, value in best["values"].items())
        scores = ", ".join(f"{name} {value:.3g} %" for name, value in best["objectives"].items())
        print(f"rank 1: {values}; {scores}")
    print("wrote " + ", ".join(str(path) for path in written))
    return 0
