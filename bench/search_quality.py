"""Quality of the search on the paper's sub-space x1–x4, against its enumerated front.

The sub-space: x1–x4 (compression and rebound shim thickness and count) free,
7·9·7·9 = 3,969 designs, the other eight variables at the paper's case 2.

``python bench/search_quality.py enumerate [--workers 2] [--db PATH]``
    Simulates every design of the sub-space with the real model, through the
    paper study's evaluator and store (so an interrupted enumeration resumes,
    and the paper study reuses the designs), and writes the table
    ``tests/data/paper_x1_x4.csv`` that the search-quality test looks designs up
    in. It does nothing when the table's model and settings hashes are the
    current ones.

``python bench/search_quality.py compare [--seeds 11] [--budget 595]``
    Hypervolume against evaluations for NSGA-II, SMS-EMOA and random search on
    the table (look-up, not simulation), printed as a table.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

ROOT = Path(__file__).resolve().parent.parent
STUDY = ROOT / "assemblies" / "studies" / "paper.yaml"
#: The same sub-space as a study of its own (free: [x1, x2, x3, x4]): what the searches run.
SUBSPACE_STUDY = ROOT / "assemblies" / "studies" / "paper_x1_x4.yaml"
TABLE = ROOT / "tests" / "data" / "paper_x1_x4.csv"
FREE = ("x1", "x2", "x3", "x4")
#: Designs simulated per store transaction: an interruption loses at most one batch.
BATCH = 96


def table_header(path: Path) -> dict[str, str]:
    """The ``# key: value`` lines at the top of an enumerated table."""
    header = {}
    if not path.exists():
        return header
    with path.open() as stream:
        for line in stream:
            if not line.startswith("#"):
                break
            key, _, value = line[1:].partition(":")
            header[key.strip()] = value.strip()
    return header


def enumerate_subspace(workers: int, db: Path) -> None:
    """Simulate the sub-space's designs not yet in the store, then write the table."""
    from tqdm import tqdm

    from acausal.optimise.runner import evaluation_session
    from acausal.optimise.store import EvaluationStore
    from acausal.optimise.study import load_study

    study = load_study(STUDY)
    fixed = dict(zip(study.variables, study.reference_codes, strict=True))
    levels = dict(zip(study.variables, study.levels, strict=True))
    designs = [
        tuple(dict(fixed, **dict(zip(FREE, free, strict=True)))[name] for name in study.variables)
        for free in itertools.product(*(range(1, levels[name] + 1) for name in FREE))
    ]
    with EvaluationStore(db) as store, evaluation_session(study, store, workers) as generation:
        header = table_header(TABLE)
        if (header.get("model_hash"), header.get("settings_hash")) == (
            generation.spec.model_hash,
            generation.spec.settings_hash,
        ):
            print(f"{TABLE} is current")
            return
        with tqdm(total=len(designs), unit="design", file=sys.stderr) as bar:
            generation.on_simulated = bar.update
            found = {}
            for start in range(0, len(designs), BATCH):
                batch = designs[start : start + BATCH]
                before = generation.hits
                found.update(generation.evaluations(batch))
                bar.update(generation.hits - before)
        _write_table(study, generation.spec, fixed, [found[codes] for codes in designs])
    print(f"wrote {TABLE}: {len(designs)} designs")


def _write_table(study, spec, fixed, evaluations) -> None:
    import io

    from acausal.files import write_atomically

    text = io.StringIO()
    text.write(
        f"# model_hash: {spec.model_hash}\n# settings_hash: {spec.settings_hash}\n"
        f"# study: {STUDY.relative_to(ROOT)}\n"
        f"# fixed: {', '.join(f'{k}={v}' for k, v in fixed.items() if k not in FREE)}\n"
    )
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow([*FREE, *study.objectives, "status"])
    index = [study.variables.index(name) for name in FREE]
    for evaluation in evaluations:
        writer.writerow(
            [
                *(evaluation.codes[i] for i in index),
                *(
                    repr(evaluation.objectives[name]) if evaluation.status == "ok" else ""
                    for name in study.objectives
                ),
                evaluation.status,
            ]
        )
    TABLE.parent.mkdir(parents=True, exist_ok=True)
    write_atomically(TABLE, text.getvalue())


CHECKPOINTS = (50, 100, 200, 300, 400, 500, 595)


def compare(seeds: int, budget: int, folder: Path) -> None:
    """Print the relative hypervolume against evaluations: median [min, max] over the seeds."""
    import tempfile
    import time

    import numpy as np

    from acausal.optimise.quality import (
        EnumeratedSpace,
        front_of,
        objectives_of,
        random_search,
        relative_hypervolume,
        replay_search,
    )
    from acausal.optimise.study import load_study

    study = load_study(SUBSPACE_STUDY)
    space = EnumeratedSpace(TABLE, study.variables, study.objectives)
    checkpoints = [c for c in CHECKPOINTS if c < budget] + [budget]
    print(
        f"{TABLE.name}: {len(space.designs)} designs, "
        f"{sum(v is None for v in space.designs.values())} failed, true front of {len(space.front)}; "
        f"hypervolume normalised to the true front's ideal-nadir, reference point 1.1"
    )
    print()
    print("| search | " + " | ".join(f"{c} designs" for c in checkpoints) + " | s/run |")
    print("|---|" + "---:|" * (len(checkpoints) + 1))
    with tempfile.TemporaryDirectory(dir=folder) as scratch:
        for name in ("nsga2", "sms-emoa", "random"):
            curves, started = [], time.perf_counter()
            for seed in range(seeds):
                if name == "random":
                    found = random_search(space, budget, seed)
                else:
                    run = replay_search(
                        study, space, Path(scratch) / f"{name}-{seed}", seed, name, budget
                    )
                    found = objectives_of(run, study.objectives)
                curves.append(
                    [relative_hypervolume(space, front_of(found[:count])) for count in checkpoints]
                )
            seconds = (time.perf_counter() - started) / seeds
            curves = 100.0 * np.array(curves)
            cells = [
                f"{np.median(column):.1f} [{column.min():.1f}, {column.max():.1f}]"
                for column in curves.T
            ]
            print(f"| {name} | " + " | ".join(cells) + f" | {seconds:.2f} |")
    print()
    print(f"relative hypervolume in per cent, median [min, max] over {seeds} seeds")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    enumerate_parser = commands.add_parser(
        "enumerate", help="simulate the sub-space, write the table"
    )
    enumerate_parser.add_argument("--workers", type=int, default=2)
    enumerate_parser.add_argument("--db", type=Path, default=ROOT / "out" / "evaluations.sqlite")
    compare_parser = commands.add_parser("compare", help="hypervolume against evaluations")
    compare_parser.add_argument("--seeds", type=int, default=11)
    compare_parser.add_argument("--budget", type=int, default=595)
    arguments = parser.parse_args()
    if arguments.command == "enumerate":
        enumerate_subspace(arguments.workers, arguments.db)
    else:
        folder = ROOT / "out"
        folder.mkdir(exist_ok=True)
        compare(arguments.seeds, arguments.budget, folder)


if __name__ == "__main__":
    main()
