"""The diagnosis's speed case: six sine tests (both directions each) and one 26 s NVH record.

The issue's budget is 30 minutes on this machine's two cores (aim: 10) for one
diagnosis of that set. The set is the paper's case-2 monotube on the rig, a unit
drawn within tolerance with no hidden effect (the generator of
:mod:`bench.monotube_validation`, rtol 1e-7): time-series sine tests at the
paper's six velocities (0.13 … 1.57 m/s, 25 mm amplitude, four cycles at 2,000
samples per cycle, each cycle's force with its own gain of 1 % spread, so that
the loops' repeatability comes from the record) and a 26 s NVH record at
5,120 Hz (its acceleration with 5 % white noise). Every built-in candidate is
tried, as a user's run would.

Printed: the wall time against the budget, then the cost model: the folds, the
hypotheses fully fitted (the baseline, each candidate past screening, each
greedy step), the model evaluations of each (full fit plus fold fits) and the
seconds per model evaluation that results.

Run: ``python bench/diagnosis_speed.py [--workers 2] [--seed 0] [--out out/diagnosis_speed]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench import monotube_validation as validation  # noqa: E402

NVH_DURATION = 26.0
SINE_CYCLES = 4
CYCLE_GAIN_SPREAD = 0.01
BUDGET_SECONDS = 30 * 60


def write_speed_set(folder: Path, seed: int) -> None:
    """Write the speed case's measurement set (module docstring) into ``folder``."""
    from acausal.procedures.force_velocity import PAPER_VELOCITIES, STROKE_AMPLITUDE, run_sine

    model = validation.generator_model("null")
    rng = np.random.default_rng(seed)
    truth, _, force_gain, displacement_gain = validation.drawn_unit(model, rng)
    folder.mkdir(parents=True, exist_ok=True)
    tests = []
    for velocity in PAPER_VELOCITIES:
        frequency = velocity / (2 * math.pi * STROKE_AMPLITUDE)
        # The rig reaches the programme's amplitude as its own (miscalibrated) sensor reads it.
        amplitude = STROKE_AMPLITUDE / (1 + displacement_gain)
        result, _ = run_sine(
            model, amplitude, frequency, SINE_CYCLES, 2000, truth, validation.GENERATOR_RTOL
        )
        cycle = np.floor(result.time * frequency).astype(int).clip(0, SINE_CYCLES - 1)
        gains = (1 + force_gain) * (1 + CYCLE_GAIN_SPREAD * rng.normal(size=SINE_CYCLES))
        name = f"sine_{velocity:g}.csv"
        validation.write_record(
            folder / name,
            {
                "time": result.time,
                "displacement": result["stroke"] * (1 + displacement_gain),
                "force": result["force"] * gains[cycle],
            },
        )
        tests.append(
            {
                "file": name,
                "procedure": "fv",
                "peak_velocity": float(velocity),
                "amplitude": STROKE_AMPLITUDE,
            }
        )
    record = validation.nvh_record(model, truth, NVH_DURATION)
    spread = validation.ACCELERATION_NOISE * float(np.std(record["acceleration"]))
    record["acceleration"] = record["acceleration"] + rng.normal(0.0, spread, len(record["time"]))
    validation.write_record(folder / "nvh.csv", record)
    tests.append({"file": "nvh.csv", "procedure": "nvh", "duration": NVH_DURATION})
    validation.write_measurement_yaml(folder, tests)


def cost_table(report: dict, seconds: float) -> str:
    """The wall time against the budget and the cost model, from a diagnosis report."""

    def total(entry):
        return entry["model_evaluations"] + entry["fold_model_evaluations"]

    fits = [("baseline", total(report["baseline"]))]
    fits += [(f"step {e['step']}: {e['name']}", total(e)) for e in report["effects"] if e["fitted"]]
    screened = sum(not e["fitted"] for e in report["effects"])
    evaluations = sum(count for _, count in fits)
    lines = [
        f"wall {seconds:.0f} s = {seconds / 60:.1f} min (budget {BUDGET_SECONDS / 60:.0f} min, "
        f"aim 10 min): {'within' if seconds <= BUDGET_SECONDS else 'OVER'} budget",
        f"folds {report['folds']}; cells {len(report['cells'])}; verdict "
        f"{report['verdict']['status']} {report['verdict']['accepted']}",
        f"hypotheses fully fitted {len(fits)} (each: 1 full fit + {report['folds']} fold fits); "
        f"candidates screened out {screened}",
        "",
        f"{'hypothesis':<32} {'model evaluations':>18}",
    ]
    lines += [f"{name:<32} {count:>18}" for name, count in fits]
    lines += [
        f"{'total':<32} {evaluations:>18}",
        "",
        f"wall seconds per model evaluation (2 workers, screening and cross-view fits "
        f"included): {seconds / max(evaluations, 1):.2f}",
    ]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="out/diagnosis_speed")
    arguments = parser.parse_args()
    from acausal.diagnose import load_measurement_set
    from acausal.diagnose.diagnosis import diagnose
    from acausal.files import write_atomically

    folder = Path(arguments.out)
    if not (folder / "measurement.yaml").exists():
        write_speed_set(folder, arguments.seed)
    began = time.perf_counter()
    report = diagnose(load_measurement_set(folder), workers=arguments.workers)
    seconds = time.perf_counter() - began
    write_atomically(folder / "diagnosis.json", json.dumps(report, indent=1))
    print(f"speed case {folder} (seed {arguments.seed}, {arguments.workers} workers, "
          f"{os.cpu_count()} cores)")  # fmt: skip
    print(cost_table(report, seconds))


if __name__ == "__main__":
    main()
