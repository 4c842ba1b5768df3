"""Blind validation of the diagnosis on data whose effect is withheld: the fast tier.

The unit is a viscous damper on a position source (the baseline the diagnosis
sees). The generator is not the candidate: its hidden friction is a Stribeck
curve (F_s = 1.3·F_c, v_s = 5 mm/s, a viscous part of 0.25·F_c per m/s) where the
candidate fits pure Coulomb friction, simulated at rtol 1e-8 and 2,000 samples
per cycle (the diagnosis runs 1e-6 and 1,000). Every run draws nuisance
within tolerance (damping ±5 %, force gain ±2 %) and 1 % Gaussian noise per
point. Magnitude classes are set by the gap the effect alone produces on the
noise-free points (weak 1.5–2.5, medium 2.5–4, strong 4–8; the class's middle
is met by bisection on F_c).

The null runs are split in two halves: the first sets the acceptance
threshold τ (the largest evidence of the best candidate in 95 % of them), the second
measures the false-positive rate at the diagnosis's threshold. Rates come with
Wilson 95 % intervals.

Run: ``python bench/diagnosis_bench.py [--null 20] [--per-class 10] [--workers 2]``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.rates import null_threshold, rate  # noqa: E402

DAMPER = """\
description: {description}
components:
  frame: {{type: fixed}}
  actuator: {{type: position_source}}
  damper: {{type: damper, parameters: {{d: 1000.0}}}}
{extra}connections:
  - [frame.flange, damper.flange_a{a}]
  - [actuator.flange, damper.flange_b{b}]
inputs:
  displacement_command: {{to: actuator.position, default: 0.0, unit: m}}
outputs:
  force: actuator.flange.f
  stroke: actuator.flange.s
"""
TRUTH = DAMPER.format(
    description="the generator, the damper with Stribeck seal friction",
    extra="  seal: {type: friction, parameters: {stribeck_velocity: 0.005}}\n",
    a=", seal.flange_a",
    b=", seal.flange_b",
)
BASELINE = DAMPER.format(description="the baseline, a viscous damper", extra="", a="", b="")
MEASUREMENT = """\
assembly: baseline.yaml
tolerances: {damper.d: 5}
gains: {force_percent: 2, displacement_percent: 0}
repeatability: {force_percent: 1.0}
effects: {friction: {between: [damper.flange_a, damper.flange_b]}}
tests:
  - {file: fv.csv, procedure: fv_points}
"""
VELOCITIES = (0.05, 0.1, 0.2, 0.3, 0.5, 0.8, 1.0)
CLASSES = {"weak": (1.5, 2.5), "medium": (2.5, 4.0), "strong": (4.0, 8.0)}
NOISE = 0.01


def _truth_model(folder: Path):
    import acausal

    path = folder / "truth.yaml"
    path.write_text(TRUTH)
    return acausal.load(path).compile()


def _points(model, coulomb: float, damping: float) -> dict:
    from acausal.procedures import run_procedure

    parameters = {
        "damper.d": damping,
        "seal.coulomb": coulomb,
        "seal.static": 1.3 * coulomb,
        # A viscous part that grows with the friction: 0.25·F_c at 1 m/s.
        "seal.viscous": 0.25 * coulomb,
    }
    return run_procedure(
        model, "fv", parameters=parameters, velocities=VELOCITIES, rtol=1e-8, samples_per_cycle=2000
    )


def effect_gap(model, coulomb: float) -> float:
    """The gap the hidden friction alone makes on noise-free points (σ = 1 % of the force)."""
    truth, base = _points(model, coulomb, 1000.0), _points(model, 0.0, 1000.0)
    z = [
        (t - b) / (NOISE * t)
        for d in ("rebound", "compression")
        for t, b in zip(truth[d], base[d], strict=True)
    ]
    return float(np.sqrt(np.mean(np.square(z))))


def coulomb_for(model, target: float) -> float:
    """F_c whose gap is ``target``, by bisection."""
    low, high = 0.0, 100.0
    for _ in range(30):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if effect_gap(model, middle) < target else (low, middle)
    return 0.5 * (low + high)


def one_run(arguments) -> dict:
    """Generate one measurement set and diagnose it blind; what it concluded."""
    coulomb, seed, folder = arguments
    from acausal.diagnose import load_measurement_set
    from acausal.diagnose.diagnosis import diagnose
    from acausal.procedures.force_velocity import write_force_velocity_csv

    rng = np.random.default_rng(seed)
    model = _truth_model(Path(folder))
    run_folder = Path(folder) / f"run-{seed}-{coulomb:.3f}"
    run_folder.mkdir(parents=True, exist_ok=True)
    (run_folder / "baseline.yaml").write_text(BASELINE)
    (run_folder / "measurement.yaml").write_text(MEASUREMENT)
    table = _points(model, coulomb, 1000.0 * (1.0 + rng.uniform(-0.05, 0.05)))
    gain = 1.0 + rng.uniform(-0.02, 0.02)
    for direction in ("rebound", "compression"):
        table[direction] = [gain * f * (1.0 + NOISE * rng.normal()) for f in table[direction]]
    write_force_velocity_csv(table, run_folder / "fv.csv")
    report = diagnose(load_measurement_set(run_folder), ["friction"])
    # Friction's first step (the damping's tolerance released competes with it).
    effect = next(e for e in report["effects"] if e["name"] == "friction")
    # Screened out: its fingerprint cannot reduce the residual, so it is never accepted.
    fitted = effect["fitted"]
    return {
        "coulomb": coulomb,
        "accepted": report["verdict"]["accepted"],
        "evidence": effect["evidence"] if fitted else -math.inf,
        "delta_bic": effect["delta_bic"] if fitted else -math.inf,
        "at_bound": bool(effect.get("at_bound")),
        "null_in_interval": bool(effect.get("null_in_interval")),
        "fitted": effect["parameters"].get("friction.coulomb", 0.0),
        "gap_before": report["gap_before"],
        "gap_after": report["gap_after"],
        "seconds": report["seconds"],
    }


def _accepted(run: dict, threshold: float) -> bool:
    """The diagnosis's acceptance rule, at another threshold."""
    return (
        run["evidence"] > threshold
        and run["delta_bic"] > 0
        and not run["at_bound"]
        and not run["null_in_interval"]
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--null", type=int, default=20, help="null runs (split in two halves)")
    parser.add_argument("--per-class", type=int, default=10, help="runs per magnitude class")
    parser.add_argument("--workers", type=int, default=2)
    arguments = parser.parse_args()
    from acausal.diagnose.diagnosis import ACCEPTANCE_THRESHOLD

    with tempfile.TemporaryDirectory() as folder:
        os.environ.setdefault("ACAUSAL_CACHE_DIR", str(Path(folder) / "cache"))
        model = _truth_model(Path(folder))
        magnitudes = {name: coulomb_for(model, 0.5 * sum(band)) for name, band in CLASSES.items()}
        jobs = [(0.0, seed, folder) for seed in range(arguments.null)]
        for index, coulomb in enumerate(magnitudes.values()):
            start = 1000 * (index + 1)
            jobs += [(coulomb, start + seed, folder) for seed in range(arguments.per_class)]
        with ProcessPoolExecutor(arguments.workers, mp_context=get_context("spawn")) as pool:
            runs = list(pool.map(one_run, jobs))
    null = [r for r in runs if r["coulomb"] == 0.0]
    half = len(null) // 2
    calibrating, testing = null[:half], null[half:]
    # τ: 95 % of the calibrating null runs stay at or below it (a screened-out run is −inf).
    suggested = null_threshold(r["evidence"] for r in calibrating)
    print(
        f"{len(runs)} blind runs, {np.mean([r['seconds'] for r in runs]):.1f} s each; the first "
        f"{half} null runs set τ = {suggested:.2f} (the threshold in use: {ACCEPTANCE_THRESHOLD:g})"
    )
    for label, threshold in (("in use", ACCEPTANCE_THRESHOLD), ("from the null half", suggested)):
        print()
        print(f"evidence > {threshold:.2f} ({label}):")
        print()
        print(
            "| scenario | F_c [N] | runs | friction accepted (rate, Wilson 95 %) | median F_c error | median gap before → after |"
        )
        print("|---|---:|---:|---|---:|---|")
        for name, coulomb in {"null (second half)": 0.0, **magnitudes}.items():
            group = testing if coulomb == 0.0 else [r for r in runs if r["coulomb"] == coulomb]
            hits = [r for r in group if _accepted(r, threshold)]
            error = (
                f"{100 * np.median([abs(r['fitted'] - coulomb) / coulomb for r in hits]):.0f} %"
                if hits and coulomb > 0
                else "-"
            )
            print(
                f"| {name} | {coulomb:.2f} | {len(group)} | {rate(len(hits), len(group))} | "
                f"{error} | {np.median([r['gap_before'] for r in group]):.2f} → "
                f"{np.median([r['gap_after'] for r in group]):.2f} |"
            )
    print()
    print("F_c error against the generator's Coulomb level (its Stribeck peak is 1.3 F_c).")


if __name__ == "__main__":
    main()
