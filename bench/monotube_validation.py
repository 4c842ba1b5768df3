"""Blind validation of the diagnosis on the paper's monotube: hidden effects from other models.

Each run writes a measurement set of the case-2 unit on the rig with one hidden
effect (or none), made by a generator that is not the library's candidate
(:mod:`bench.generators`: a cavity-volume state, adiabatic gas pockets, a
second-order shim stack, Stribeck friction, Dahl friction in the mount, oil
warming through the programme with a van der Waals charge, hose chambers on
the rig actuator behind laminar lines; outside the library, a laminar bypass
across the piston; beyond spec, the compression shims 1–4 tolerances thick),
and runs ``diagnose`` on it blind, against the baseline
``assemblies/monotube_on_rig.yaml`` with every built-in candidate. The fast tier
of the issue: three velocities (0.13, 0.52, 1.57 m/s, both directions) and a 5 s
NVH record.

What makes the data unlike the diagnosis's own model runs:

- nuisance: every tolerance of the paper's case-2 measurement set (shim
  thickness, bleeds, ports, preload) and the force and displacement gains drawn
  from N(0, (tolerance/2)²), clipped at ±tolerance;
- the generator runs at rtol 1e-7 (the diagnosis: 1e-6 fv, 1e-5 NVH), its fv
  at 2,000 samples per cycle (the diagnosis: 1,000), its NVH record at 10,240 Hz,
  then low-pass filtered with zero phase and decimated to the programme's 5,120 Hz
  as an acquisition chain would;
- noise: each peak force with 2 % Gaussian noise (the declared repeatability),
  the acceleration with white noise of 5 % of its RMS.

Magnitude classes are set as the fast tier's: by the gap the effect alone makes
on noise-free data of the nominal unit (weak 2, medium 3.2, strong 6, met by
bisection on the generator's magnitude).

Reported per run: the verdict, the candidates ranked (fitted by ΔL, then the
screened-out by score), the true effect's rank, the fitted parameters, gap
before and after, seconds. Summary: each scenario's effect-alone gap (an effect
that stays below the weak class even at the top of its plausible range is
marked: its runs test that nothing false is credited, not detection), top-1 and
top-3 accuracy and the null false-positive rate with Wilson 95 % intervals, and
the confusion matrix of the first effect accepted.

Run: ``python bench/monotube_validation.py [--scenarios null,cavitation,...]
[--runs 1] [--magnitude medium] [--workers 2] [--out out/monotube_validation]``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import zlib
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml

REPOSITORY = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPOSITORY))

from bench.generators import register_generators  # noqa: E402

ON_RIG = REPOSITORY / "assemblies" / "monotube_on_rig.yaml"
CASE2 = REPOSITORY / "assemblies" / "measurements" / "paper_case2" / "measurement.yaml"
VELOCITIES = (0.13, 0.52, 1.57)
NVH_DURATION = 5.0
GENERATOR_RTOL = 1e-7
GENERATOR_RATE = 10240.0
FORCE_NOISE = 0.02
ACCELERATION_NOISE = 0.05
TARGET_GAPS = {"weak": 2.0, "medium": 3.2, "strong": 6.0}
# The generator's magnitude range per effect (bisection), and how it is applied.
MAGNITUDES = {
    "cavitation": (0.0, 0.95),  # fraction of the gas charge lost
    "aeration": (0.0, 0.05),  # free gas volume fraction at 30 bar
    "valve_inertia": (0.0, 1.0 / 40.0),  # 1/f_n [s] of the second-order stack
    "friction": (0.0, 300.0),  # Coulomb level of the Stribeck curve [N]
    "mount_hysteresis": (0.0, 150.0),  # F_c of the Dahl element [N]
    "thermal": (0.0, 40.0),  # the oil's rise by the NVH record [K]
    # Hose volume / actuator chamber volume; from 0.6 the rig's PID loop rings (the fv
    # amplitude correction does not converge).
    "rig_compliance": (0.0, 0.5),
    # Not in the library: a laminar bypass across the piston [kg/(s·Pa)] (a worn band).
    "piston_bypass": (0.0, 1.0e-7),
    # A tolerance beyond spec: the compression stack's shims this many tolerances thick.
    "beyond_spec": (1.0, 4.0),
}
BEYOND_SPEC_PATH = "damper.compression_valve.shim_thickness"
NODE_VOLUMES = {"rebound_on_rod.port": 2 * 6.46e-5, "compression_on_rod.port": 2 * 2.5447e-4}
# Thermal: the sine tests run at this share of the NVH record's temperature rise.
SINE_TEST_WARMING = 0.7
OIL_CUBIC_EXPANSION = 6.4e-4  # 1/K, mineral oil: ρ = ρ_0/(1 + α_v·ΔT)
NITROGEN_VAN_DER_WAALS = (0.137, 3.87e-5)  # a [Pa·m⁶/mol²], b [m³/mol]
# Rig compliance: hose chambers (wall-softened bulk modulus) behind a line of time constant τ.
ACTUATOR_CHAMBER_VOLUME = 9.32e-5
HOSE_BULK_MODULUS = 5.0e8
HOSE_TIME_CONSTANT = 1.0e-3


def heated_charge(pressure: float, temperature: float, rise: float) -> float:
    """A nitrogen charge at constant volume warmed by ``rise`` [K], van der Waals gas."""
    from scipy.optimize import brentq

    a, b = NITROGEN_VAN_DER_WAALS
    gas_constant = 8.314462618
    ideal = gas_constant * temperature / pressure
    molar_volume = brentq(
        lambda v: gas_constant * temperature / (v - b) - a / v**2 - pressure, 0.5 * ideal, 2 * ideal
    )
    return gas_constant * (temperature + rise) / (molar_volume - b) - a / molar_volume**2


def thermal_overrides(values: dict, rise: float) -> dict:
    """The damper's oil and gas ``rise`` [K] warmer: temperatures, densities, gas charge."""
    overrides = {}
    for path, value in values.items():
        if not path.startswith("damper."):
            continue
        if path.endswith(".temperature"):
            overrides[path] = value + rise
        elif path.endswith((".reference_density", ".density")):
            overrides[path] = value / (1.0 + OIL_CUBIC_EXPANSION * rise)
        elif path.endswith(".charge_pressure"):
            temperature = values[path.rsplit(".", 1)[0] + ".temperature"]
            overrides[path] = heated_charge(value, temperature, rise)
    return overrides


def generator_tree(effect: str, magnitude: float, values=None) -> tuple[dict, dict, dict]:
    """The generator's assembly tree, its parameter overrides and the NVH record's extra ones.

    ``values`` are the unit's parameters (the thermal generator warms them).
    """
    from acausal.diagnose.effects import assembly_tree

    tree = assembly_tree(ON_RIG)
    damper = tree["components"]["damper"]["document"]
    parts, connections = damper["components"], damper["connections"]
    overrides: dict[str, float] = {}
    nvh_overrides: dict[str, float] = {}
    if effect == "cavitation":
        for node in NODE_VOLUMES:
            name = node.split("_on_")[0] + "_cavity"
            parts[name] = {"type": "cavity_volume"}
            connections.append([f"{name}.port", node])
        overrides["damper.gas.charge_pressure"] = 3.0e6 * (1.0 - magnitude)
    elif effect == "aeration":
        for node, volume in NODE_VOLUMES.items():
            name = node.split("_on_")[0] + "_gas_pocket"
            parts[name] = {"type": "gas_pocket"}
            connections.append([f"{name}.port", node])
            overrides[f"damper.{name}.gas_volume"] = max(magnitude, 1e-9) * volume
    elif effect == "valve_inertia":
        for name in ("rebound_valve", "compression_valve"):
            parts[name]["type"] = "second_order_shim_stack_valve"
            # f_n from 1/f_n; the null (1/f_n = 0) is a 40 kHz stack.
            overrides[f"damper.{name}.natural_frequency"] = 1.0 / max(magnitude, 2.5e-5)
    elif effect == "friction":
        tree["components"]["hidden_seal"] = {
            "type": "friction",
            "parameters": {"stribeck_velocity": 0.005},
        }
        tree["connections"] += [["hidden_seal.flange_a", "damper.rod"]]
        tree["connections"] += [["hidden_seal.flange_b", "damper.body"]]
        overrides.update(
            {
                "hidden_seal.coulomb": magnitude,
                "hidden_seal.static": 1.3 * magnitude,
                "hidden_seal.viscous": 0.25 * magnitude,
            }
        )
    elif effect == "mount_hysteresis":
        tree["components"]["hidden_mount_friction"] = {"type": "dahl_friction"}
        tree["connections"] += [["hidden_mount_friction.flange_a", "mount.flange_a"]]
        tree["connections"] += [["hidden_mount_friction.flange_b", "mount.flange_b"]]
        overrides["hidden_mount_friction.coulomb"] = magnitude
    elif effect == "thermal":
        if values is not None:
            overrides = thermal_overrides(values, SINE_TEST_WARMING * magnitude)
            nvh_overrides = thermal_overrides(values, magnitude)
    elif effect == "rig_compliance":
        rig = tree["components"]["rig"]["document"]
        # A vanishing hose at the null, its line scaled to keep τ: not a stiff branch.
        volume = max(magnitude, 1e-6) * ACTUATOR_CHAMBER_VOLUME
        conductance = volume * 870.0 / HOSE_BULK_MODULUS / HOSE_TIME_CONSTANT
        for side in ("a", "b"):
            rig["components"][f"hose_{side}"] = {
                "type": "chamber",
                "parameters": {"bulk_modulus": HOSE_BULK_MODULUS},
                "start": {"port.p": 1.05e7},
            }
            rig["components"][f"hose_line_{side}"] = {"type": "laminar_restriction"}
            rig["connections"] += [
                [f"hose_line_{side}.a", f"actuator.port_{side}"],
                [f"hose_line_{side}.b", f"hose_{side}.port"],
            ]
            overrides[f"rig.hose_{side}.volume"] = volume
            overrides[f"rig.hose_line_{side}.conductance"] = conductance
    elif effect == "piston_bypass":
        parts["hidden_bypass"] = {"type": "laminar_restriction"}
        connections.append(["hidden_bypass.a", "rebound_on_rod.port"])
        connections.append(["hidden_bypass.b", "compression_on_rod.port"])
        overrides["damper.hidden_bypass.conductance"] = magnitude
    elif effect == "beyond_spec":
        if values is not None:
            tolerance = yaml.safe_load(CASE2.read_text())["tolerances"][BEYOND_SPEC_PATH] / 100
            overrides[BEYOND_SPEC_PATH] = values[BEYOND_SPEC_PATH] * (1 + magnitude * tolerance)
    elif effect != "null":
        raise SystemExit(f"no generator for '{effect}'; known: null, {', '.join(MAGNITUDES)}")
    return tree, overrides, {**overrides, **nvh_overrides}


def generator_model(effect: str):
    from acausal import load
    from acausal.diagnose.effects import assembly_tree, write_assembly_tree

    if effect in ("null", "thermal", "beyond_spec"):  # parameters only: the baseline's structure
        return load(ON_RIG).compile()
    tree, _, _ = generator_tree(effect, 0.0)
    return load(write_assembly_tree(tree, assembly_tree(ON_RIG), f"generator+{effect}")).compile()


def _values(model, parameters: dict) -> dict:
    """Every parameter of ``model``: its defaults under ``parameters``."""
    return {**model.default_parameters(), **parameters}


def case2_unit(model) -> tuple[dict, dict, dict]:
    """The case-2 design's parameters, its tolerances [fraction] and gains [fraction]."""
    from acausal.design import load_design

    data = yaml.safe_load(CASE2.read_text())
    design = dict(data["design"])
    design["design_space"] = str(REPOSITORY / "catalogs" / design["design_space"])
    parameters = load_design(design, model=model)
    tolerances = {path: percent / 100.0 for path, percent in data["tolerances"].items()}
    gains = {key: percent / 100.0 for key, percent in data["gains"].items()}
    return parameters, tolerances, gains


def simulate(model, parameters, nvh_parameters, velocity_scale=1.0) -> tuple[dict, dict]:
    """The generator's fv table at the measured velocities and its NVH record at 5,120 Hz.

    ``nvh_parameters`` are the record's (the oil may have warmed by then).
    """
    from acausal.procedures import run_procedure

    table = run_procedure(
        model,
        "fv",
        parameters=parameters,
        velocities=tuple(v * velocity_scale for v in VELOCITIES),
        rtol=GENERATOR_RTOL,
        samples_per_cycle=2000,
    )
    return table, nvh_record(model, nvh_parameters, NVH_DURATION)


def nvh_record(model, parameters, duration: float) -> dict:
    """The NVH programme's record of ``duration`` [s] at 5,120 Hz, through the acquisition chain."""
    from scipy.signal import decimate

    from acausal.procedures import signals
    from acausal.procedures.nvh import SAMPLE_RATE, SEED

    # The programme's command at the generator's rate: the same noise, as the rig plays it.
    times, command = signals.band_limited_noise(
        duration, SAMPLE_RATE, peak_to_peak=0.010, seed=SEED
    )
    fine = np.arange(int(round(duration * GENERATOR_RATE)) + 1) / GENERATOR_RATE
    result = signals.drive(
        model, fine, np.interp(fine, times, command), GENERATOR_RATE, parameters, GENERATOR_RTOL
    )
    factor = int(round(GENERATOR_RATE / SAMPLE_RATE))
    record = {
        "time": result.time[::factor],
        "displacement": result["stroke"][::factor],
        "force": result["force"][::factor],
        # Anti-alias FIR, zero phase, then every second sample: the acquisition chain.
        "acceleration": decimate(result["rod_acceleration"], factor, ftype="fir", zero_phase=True),
    }
    count = min(len(v) for v in record.values())
    return {k: np.asarray(v[:count]) for k, v in record.items()}


def effect_gap(model, effect, magnitude, unit, baseline) -> float:
    """The gap (√ mean z²) the effect alone makes on noise-free data of the nominal unit."""
    from acausal.procedures.nvh import psd_read_out

    _, overrides, nvh_overrides = generator_tree(effect, magnitude, _values(model, unit))
    table, record = simulate(model, {**unit, **overrides}, {**unit, **nvh_overrides})
    z = [
        (f - b) / (FORCE_NOISE * f)
        for d in ("rebound", "compression")
        for f, b in zip(table[d], baseline[0][d], strict=True)
    ]
    levels = psd_read_out(record["acceleration"], 5120.0)
    z += list((levels - baseline[1]) / 1.5)
    return float(np.sqrt(np.mean(np.square(z))))


def magnitude_for(model, effect, target, unit, baseline) -> tuple[float, float]:
    """The generator's magnitude whose effect-alone gap is ``target``, and that gap.

    The top of the effect's range when even it falls short: said in the summary.
    """
    low, high = MAGNITUDES[effect]
    largest = effect_gap(model, effect, high, unit, baseline)
    if largest < target:
        return high, largest
    for _ in range(8):
        middle = 0.5 * (low + high)
        low, high = (
            (middle, high)
            if effect_gap(model, effect, middle, unit, baseline) < target
            else (low, middle)
        )
    return 0.5 * (low + high), effect_gap(model, effect, 0.5 * (low + high), unit, baseline)


def write_measurement_set(folder: Path, table: dict, record: dict) -> None:
    from acausal.procedures.force_velocity import write_force_velocity_csv

    folder.mkdir(parents=True, exist_ok=True)
    data = yaml.safe_load(CASE2.read_text())
    data["assembly"] = str(ON_RIG)
    data["design"]["design_space"] = str(REPOSITORY / "catalogs" / data["design"]["design_space"])
    data["repeatability"] = {"force_percent": 100 * FORCE_NOISE, "psd_dB": 1.5}
    data["tests"] = [
        {"file": "fv_points.csv", "procedure": "fv_points"},
        {"file": "nvh.csv", "procedure": "nvh", "duration": NVH_DURATION},
    ]
    (folder / "measurement.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    table = {**table, "velocity": list(VELOCITIES)}
    write_force_velocity_csv(table, folder / "fv_points.csv")
    columns = list(record)
    rows = np.column_stack([record[c] for c in columns])
    np.savetxt(folder / "nvh.csv", rows, delimiter=",", header=",".join(columns), comments="")


def drawn_unit(model, rng) -> tuple[dict, dict, float, float]:
    """A unit off the line: the case-2 design with every tolerance and gain drawn.

    Each from N(0, (tolerance/2)²), clipped at ±tolerance. Returns the unit's
    parameters, the relative deviations ``{path: δ}``, the force gain and the
    displacement gain.
    """
    unit, tolerances, gains = case2_unit(model)

    def draw(tolerance):
        return float(np.clip(rng.normal(0.0, tolerance / 2.0), -tolerance, tolerance))

    truth = dict(unit)
    defaults = model.default_parameters()
    nuisance = {path: draw(t) for path, t in tolerances.items()}
    for path, delta in nuisance.items():
        truth[path] = truth.get(path, defaults[path]) * (1.0 + delta)
    return truth, nuisance, draw(gains["force_percent"]), draw(gains["displacement_percent"])


def one_run(effect, magnitude, alone_gap, seed, folder, workers) -> dict:
    from acausal.diagnose import load_measurement_set
    from acausal.diagnose.diagnosis import diagnose

    register_generators()
    model = generator_model(effect)
    rng = np.random.default_rng(seed)
    truth, nuisance, force_gain, displacement_gain = drawn_unit(model, rng)
    _, overrides, nvh_overrides = generator_tree(effect, magnitude, _values(model, truth))
    table, record = simulate(
        model,
        {**truth, **overrides},
        {**truth, **nvh_overrides},
        1.0 / (1.0 + displacement_gain),
    )
    for direction in ("rebound", "compression"):
        table[direction] = [
            f * (1.0 + force_gain) * (1.0 + FORCE_NOISE * rng.normal()) for f in table[direction]
        ]
    spread = ACCELERATION_NOISE * float(np.std(record["acceleration"]))
    record["acceleration"] = record["acceleration"] + rng.normal(0.0, spread, len(record["time"]))
    write_measurement_set(folder, table, record)
    began = time.perf_counter()
    measurement = load_measurement_set(folder)
    report = diagnose(measurement, workers=workers)
    seconds = time.perf_counter() - began
    true_gap = true_model_gap(
        model,
        measurement,
        ({**truth, **overrides}, {**truth, **nvh_overrides}),
        force_gain,
        displacement_gain,
    )
    from acausal.compile.cache import write_atomically

    write_atomically(folder / "diagnosis.json", json.dumps(report, indent=1))
    fitted = sorted(
        (e for e in report["effects"] if e["fitted"] and e["step"] == 1),
        key=lambda e: -e["delta_nll"],
    )
    screened = [
        c["name"]
        for c in report["screening"][0]["candidates"]
        if c["name"] not in {e["name"] for e in fitted}
    ]
    ranking = [e["name"] for e in fitted] + screened
    return {
        "effect": effect,
        "magnitude": magnitude,
        "effect_alone_gap": alone_gap,
        "seed": seed,
        "nuisance": nuisance,
        "force_gain": force_gain,
        "displacement_gain": displacement_gain,
        "verdict": report["verdict"],
        "ranking": ranking,
        "rank_of_truth": ranking.index(effect) + 1 if effect in ranking else None,
        "screening": report["screening"][0]["candidates"],
        "fitted": {
            e["name"]: {"delta_nll": e["delta_nll"], "parameters": e["parameters"]} for e in fitted
        },
        "gap_before": report["gap_before"],
        "gap_after": report["gap_after"],
        # The generator itself at the truth, gains included: the best any model can do.
        "gap_true_model": true_gap,
        "shrink": report["shrink"],
        "shrink_true_model": report["gap_before"] / true_gap,
        "seconds": seconds,
    }


def true_model_gap(model, measurement, parameters, force_gain, displacement_gain) -> float:
    """√(mean z²) of the generator at the truth over the measurement set's calibration cells.

    ``parameters`` are the sine tests' and the NVH record's (the oil may have warmed).
    """
    from acausal.diagnose.calibrate import evaluate, observations_of

    observations = observations_of(measurement)
    scale = 1.0 / (1.0 + displacement_gain)
    sines = observations.select(
        points=[replace(p, velocity=p.velocity * scale) for p in observations.points], spectra=[]
    )
    fv = evaluate(model, parameters[0], sines)
    z = list((fv.predicted * (1.0 + force_gain) - fv.measured) / fv.sigma)
    nvh = evaluate(model, parameters[1], observations.select(points=[]))
    for spectrum, predicted in zip(observations.spectra, nvh.spectra, strict=True):
        z += list((predicted - spectrum.measured) / observations.psd_dB)
    return float(np.sqrt(np.mean(np.square(z))))


def wilson(successes: int, trials: int) -> tuple[float, float]:
    if trials == 0:
        return (math.nan, math.nan)
    z = 1.959964
    p = successes / trials
    centre = (p + z * z / (2 * trials)) / (1 + z * z / trials)
    half = (
        z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / (1 + z * z / trials)
    )
    return (centre - half, centre + half)


def summary(runs: list[dict]) -> str:
    lines = [
        "| scenario | effect-alone gap | runs | top-1 | top-3 | accepted (first) "
        "| gap before → after | s/run |"
    ]
    lines.append("|---|---|---|---|---|---|---|---|")
    for effect in dict.fromkeys(r["effect"] for r in runs):
        mine = [r for r in runs if r["effect"] == effect]
        first = [_first_accepted(r) for r in mine]
        if effect == "null":
            positives = sum(f != "none" for f in first)
            low, high = wilson(positives, len(mine))
            top1 = f"FPR {positives}/{len(mine)} [{low:.2f}, {high:.2f}]"
            top3 = "–"
        else:
            hits1 = sum(f == effect for f in first)
            hits3 = sum((r["rank_of_truth"] or 99) <= 3 for r in mine)
            low1, high1 = wilson(hits1, len(mine))
            low3, high3 = wilson(hits3, len(mine))
            top1 = f"{hits1}/{len(mine)} [{low1:.2f}, {high1:.2f}]"
            top3 = f"{hits3}/{len(mine)} [{low3:.2f}, {high3:.2f}]"
        gaps = ", ".join(
            f"{r['gap_before']:.2f} → {r['gap_after']:.2f}"
            + (f" (true model {r['gap_true_model']:.2f})" if "gap_true_model" in r else "")
            for r in mine
        )
        seconds = np.mean([r["seconds"] for r in mine])
        alone = mine[0].get("effect_alone_gap", math.nan)
        # Below the weak class even at the top of its range: not a detection test.
        below = " (below weak)" if alone < TARGET_GAPS["weak"] else ""
        alone_text = "–" if effect == "null" else f"{alone:.2f}{below}"
        lines.append(
            f"| {effect} | {alone_text} | {len(mine)} | {top1} | {top3} "
            f"| {', '.join(first)} | {gaps} | {seconds:.0f} |"
        )
    return "\n".join(lines) + "\n\n" + confusion(runs)


def _first_accepted(run: dict) -> str:
    """The effect a run credited first, or ``"none"``."""
    return run["verdict"]["accepted"][0] if run["verdict"]["accepted"] else "none"


def confusion(runs: list[dict]) -> str:
    """Rows: the hidden effect; columns: the first effect accepted (or none); counts."""
    hidden = list(dict.fromkeys(r["effect"] for r in runs))
    credited = sorted({_first_accepted(r) for r in runs} - {"none"}) + ["none"]
    lines = [
        "| hidden \\ first accepted | " + " | ".join(credited) + " |",
        "|---|" + "---:|" * len(credited),
    ]
    for effect in hidden:
        first = [_first_accepted(r) for r in runs if r["effect"] == effect]
        lines.append(f"| {effect} | " + " | ".join(str(first.count(c)) for c in credited) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", default="null," + ",".join(MAGNITUDES))
    parser.add_argument("--runs", type=int, default=1, help="runs per scenario")
    parser.add_argument("--magnitude", default="medium", choices=sorted(TARGET_GAPS))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="out/monotube_validation")
    arguments = parser.parse_args()
    register_generators()
    out = Path(arguments.out)
    out.mkdir(parents=True, exist_ok=True)
    results_file = out / "runs.json"
    runs = json.loads(results_file.read_text()) if results_file.exists() else []
    done = {(r["effect"], r["seed"]) for r in runs}
    for effect in arguments.scenarios.split(","):
        magnitude, alone_gap = 0.0, 0.0
        if effect != "null":
            model = generator_model(effect)
            unit, _, _ = case2_unit(model)
            from acausal.procedures.nvh import psd_read_out

            _, overrides, nvh_overrides = generator_tree(effect, 0.0, _values(model, unit))
            base_table, base_record = simulate(
                model, {**unit, **overrides}, {**unit, **nvh_overrides}
            )
            baseline = (base_table, psd_read_out(base_record["acceleration"], 5120.0))
            magnitude, alone_gap = magnitude_for(
                model, effect, TARGET_GAPS[arguments.magnitude], unit, baseline
            )
            print(
                f"{effect}: {arguments.magnitude} magnitude {magnitude:.4g}, "
                f"effect-alone gap {alone_gap:.2f}",
                file=sys.stderr,
            )
        for run in range(arguments.runs):
            seed = arguments.seed + 1000 * run + zlib.crc32(effect.encode()) % 997
            if (effect, seed) in done:
                continue
            folder = out / f"{effect}_{seed}"
            result = one_run(effect, magnitude, alone_gap, seed, folder, arguments.workers)
            runs.append(result)
            # Every finished run is kept: an interrupted benchmark resumes.
            from acausal.compile.cache import write_atomically

            write_atomically(results_file, json.dumps(runs, indent=1))
            print(
                f"{effect} seed {seed}: accepted {result['verdict']['accepted']}, "
                f"ranking {result['ranking'][:3]}, {result['seconds']:.0f} s",
                file=sys.stderr,
            )
    print(summary(runs))


if __name__ == "__main__":
    main()
