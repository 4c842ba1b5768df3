"""``acausal optimize STUDY`` (also ``optimise``): run a study, write its front and evaluations.

Writes to ``--out`` (default ``out/<study name>``): ``pareto.csv``, ``evaluations.csv``,
``decision.json``, ``decision.md``, the figures (``pareto.png``, ``parallel_coordinates.png``,
``top_*.png``) and ``checkpoint.json``; the store is ``--db`` (default
``<out>/evaluations.sqlite``; give several studies one file to share their
evaluations). A progress bar goes to stderr, a summary to stdout.

Nothing is computed before the arguments are checked and ``--out`` and the
store's folder are created and test-written. Every evaluation is committed to
the store as it finishes, so if the outputs cannot be written at the end, the
results are written to a temporary folder instead, and if that fails too, the
message names the store that holds them (``--resume`` then writes the outputs
without simulating anything again).
"""

from __future__ import annotations

import json
from pathlib import Path

from acausal.cli.arguments import parameter_overrides, positive_integer, write_or_fall_back
from acausal.errors import InputDataError
from acausal.files import prepare_output_folder
from acausal.optimise.store import EvaluationStore


def add_parser(commands) -> None:
    """Register the ``optimize`` subcommand (alias ``optimise``) on the ``acausal`` subparsers."""
    parser = commands.add_parser(
        "optimize", aliases=["optimise"], help="search a design space for the Pareto front"
    )
    parser.add_argument("study", help="study YAML (e.g. assemblies/studies/paper.yaml)")
    parser.add_argument(
        "--budget", type=positive_integer, help="unique designs to simulate (default: the study's)"
    )
    parser.add_argument(
        "--workers", type=positive_integer, default=1, help="local worker processes"
    )
    parser.add_argument(
        "--dask",
        metavar="ADDRESS",
        help="evaluate on the Dask scheduler at ADDRESS (tcp://HOST:8786)",
    )
    parser.add_argument("--db", help="evaluation store (default: OUT/evaluations.sqlite)")
    parser.add_argument(
        "--resume", action="store_true", help="continue from OUT/checkpoint.json, or from the store"
    )
    parser.add_argument("--set-file", help="YAML mapping {parameter path: value in SI}, fixed")
    parser.add_argument("--out", help="output folder (default: out/STUDY_NAME)")
    parser.set_defaults(handler=run)


def run(arguments) -> int:
    """Run ``arguments.study``; returns the exit status."""
    # deferred: the search imports pymoo and scipy, which --help and the other commands do not
    from acausal.optimise.front import study_front, write_outputs

    # deferred: the runner imports pymoo and tqdm, as above
    from acausal.optimise.runner import run_study

    # deferred: a study ranks with pymoo and scipy (optimise.ranking), as above
    from acausal.optimise.study import load_study

    # The same reading of --set-file as `acausal simulate`; no design, no --set here.
    fixed = parameter_overrides(set_file=arguments.set_file)
    study = load_study(arguments.study, fixed)
    out = prepare_output_folder(arguments.out or Path("out") / study.name)
    db = Path(arguments.db).expanduser() if arguments.db else out / "evaluations.sqlite"
    prepare_output_folder(db.parent, "--db")
    with EvaluationStore(db) as store:
        run = run_study(
            study,
            out,
            store,
            arguments.workers,
            arguments.budget,
            arguments.resume,
            dask=arguments.dask,
        )
        evaluations = store.evaluations(run.study_id)
        front = study_front(evaluations, study.objectives)
        failed = sum(e.status == "failed" for e in evaluations)
        print(
            f"{study.name}: {run.simulated} designs simulated for the study ({run.simulated_now} now, "
            f"{failed} failed), {run.hits} cache hits, {run.generations} generations, "
            f"front of {len(front)}, stopped by {run.stop_reason}, {run.seconds:.1f} s"
        )
        try:
            written = write_or_fall_back(
                out, lambda folder: write_outputs(study, store, run.study_id, folder), "optimize"
            )
        except InputDataError as error:
            raise InputDataError(
                f"{error.message}; every evaluation is kept in the store {store.path}",
                hint="free some disk space and run again with --resume: nothing is simulated again",
            ) from None
    decision = next((path for path in written if path.name == "decision.json"), None)
    if decision is not None:
        best = json.loads(decision.read_text())["ranking"][0]
        values = ", ".join(f"{name} {value}" for name, value in best["values"].items())
        scores = ", ".join(f"{name} {value:.3g} %" for name, value in best["objectives"].items())
        print(f"rank 1: {values}; {scores}")
    print("wrote " + ", ".join(str(path) for path in written))
    return 0
