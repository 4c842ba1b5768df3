"""Blind validation of the diagnosis on the paper's monotube: hidden effects from other models.

Each run writes a measurement set of the case-2 unit on the rig with one hidden
effect (or none), made by a generator that is not the library's candidate
(:mod:`bench.generators`: a cavity-volume state, adiabatic gas pockets, a
second-order shim stack with a squeeze film, Stribeck friction, Dahl friction in the mount, oil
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
- noise: each peak force with 2 % Gaussian noise (the declared repeatability);
  the acceleration with the PSD's repeat-to-repeat spread of 1.5 dB (the declared
  ``psd_dB``: each 10 Hz band of its spectrum scaled at random, :func:`repeat_spread`),
  then white noise of 5 % of its RMS. Without the spread, the generator's own PSD
  differed from its record's by 0.09 dB RMS: the PSD view would be near noise-free
  while judged at 1.5 dB, and the true model's gap would sit near 0.5, not 1.

Magnitude classes are set as the fast tier's: by the gap the effect alone makes
on noise-free data of the nominal unit (weak 2, medium 3.2, strong 6, met by
bisection on the generator's magnitude).

Reported per run: the verdict, the candidates ranked (fitted by evidence, then the
screened-out by score), the true effect's rank, the fitted parameters, gap
before and after, the generator's own gap at the truth, seconds. Summary, per
scenario and class: its effect-alone gap (an effect that stays below the weak
class even at the top of its plausible range is marked: its runs test that
nothing false is credited, not detection), the share judged correct and top-3,
with Wilson 95 % intervals (null: nothing accepted and nothing out of spec;
single: the first effect accepted is the hidden one; pair: the accepted set is
the pair; outside the library: ``unexplained``; beyond spec:
``tolerance_out_of_spec`` naming the compression shims), the first
effect accepted, the recovered parameter's median relative error (where the
generator's magnitude and the candidate's parameter mean the same thing), the
median shrink efficiency (G0 − Gk)/(G0 − G_true), and the confusion matrix.

The frozen benchmark (``--frozen``, sim2real.md §5): 120 null runs, 20 runs of
each library effect at each class, of six pairs, of an effect outside the
library and of a tolerance beyond spec (700 runs). The first half of the null
runs runs first and freezes τ (:func:`bench.rates.null_threshold` of each run's
best step-1 evidence, the held-out ΔL over the dispersion, among candidates passing
the other rules; written to ``threshold.json``); every other run is diagnosed at
that τ, so the second half of the null runs measures the false-positive rate at
it. Every finished run is kept in ``runs.json`` (an interrupted benchmark resumes)
and its report in its folder. At 3–23 minutes a run on one core (some 90 h in all
on two) it needs a cluster: ``--dask ADDRESS`` sends each run to a Dask worker
(one process each), started from a clone of this repository at the same commit
(``PYTHONPATH=$PWD dask worker ADDRESS``; a worker running other code is refused).

Run: ``python bench/monotube_validation.py [--scenarios null,cavitation,...]
[--runs 1] [--magnitude medium] [--threshold TAU] [--workers 2]
[--out out/monotube_validation]``, or ``python bench/monotube_validation.py
--frozen [--runs 20] [--null-runs 120] [--dask ADDRESS]``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import zlib
from pathlib import Path

import numpy as np
import yaml

REPOSITORY = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPOSITORY))

from acausal.diagnose.diagnosis import RELEASE_PREFIX  # noqa: E402
from acausal.procedures.nvh import SAMPLE_RATE  # noqa: E402
from bench.generators import register_generators  # noqa: E402
from bench.rates import null_threshold, rate  # noqa: E402

ON_RIG = REPOSITORY / "assemblies" / "monotube_on_rig.yaml"
CASE2 = REPOSITORY / "assemblies" / "measurements" / "paper_case2" / "measurement.yaml"
VELOCITIES = (0.13, 0.52, 1.57)
NVH_DURATION = 5.0
GENERATOR_RTOL = 1e-7
GENERATOR_RATE = 10240.0
FORCE_NOISE = 0.02
ACCELERATION_NOISE = 0.05
# The PSD's spread from one repeat of the programme to the next (sim2real.md §5: about
# 1.5 dB), as declared in the set's repeatability: each 10 Hz band (the Welch grid) of the
# record's spectrum is scaled by its own N(0, σ²) dB. The 512-point Hamming window mixes
# each read-out band with its neighbours, so the read-out levels move by 0.64 σ
# (measured on white noise; neighbouring bands correlate by 0.54).
PSD_REPEAT_SPREAD = 1.5
SPREAD_PER_BAND = PSD_REPEAT_SPREAD / 0.64
SPREAD_BAND = 10.0  # Hz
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


def generator_tree(effects: dict[str, float], values=None) -> tuple[dict, dict, dict]:
    """The generator's assembly tree, its parameter overrides and the NVH record's own.

    ``effects`` are ``{effect: magnitude}``, hidden in order (none: the null); ``values``
    are the unit's parameters (the thermal and beyond-spec generators change them).
    """
    from acausal.diagnose.effects import assembly_tree

    tree = assembly_tree(ON_RIG)
    overrides: dict[str, float] = {}
    nvh_overrides: dict[str, float] = {}
    for effect, magnitude in effects.items():
        unit = None if values is None else {**values, **overrides}
        _hide(tree, effect, magnitude, unit, overrides, nvh_overrides)
    return tree, overrides, {**overrides, **nvh_overrides}


def _hide(tree, effect, magnitude, values, overrides, nvh_overrides) -> None:
    """Add one hidden effect's generator to ``tree`` and its parameters to the overrides."""
    damper = tree["components"]["damper"]["document"]
    parts, connections = damper["components"], damper["connections"]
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
            parts[name]["type"] = "squeeze_film_shim_stack_valve"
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
            overrides.update(thermal_overrides(values, SINE_TEST_WARMING * magnitude))
            nvh_overrides.update(thermal_overrides(values, magnitude))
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
    else:
        raise SystemExit(f"no generator for '{effect}'; known: {', '.join(MAGNITUDES)}")


def hidden(scenario: str) -> tuple[str, ...]:
    """The effects a scenario hides: ``null`` none, ``a+b`` a pair."""
    return () if scenario == "null" else tuple(scenario.split("+"))


def generator_model(scenario: str):
    from acausal import load
    from acausal.diagnose.effects import assembly_tree, write_assembly_tree

    effects = hidden(scenario)
    if set(effects) <= {"thermal", "beyond_spec"}:  # parameters only: the baseline's structure
        return load(ON_RIG).compile()
    tree, _, _ = generator_tree(dict.fromkeys(effects, 0.0))
    stem = "generator+" + "+".join(effects)
    return load(write_assembly_tree(tree, assembly_tree(ON_RIG), stem)).compile()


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
    from acausal.procedures.nvh import SEED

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


def repeat_spread(signal: np.ndarray, sample_rate: float, rng) -> np.ndarray:
    """``signal`` as another repeat of the programme records it: its spectrum scaled per
    :data:`SPREAD_BAND` by N(0, :data:`SPREAD_PER_BAND`²) dB (interpolated in dB between
    the bands' centres, zero phase)."""
    spectrum = np.fft.rfft(signal)
    frequencies = np.fft.rfftfreq(len(signal), 1.0 / sample_rate)
    centres = np.arange(0.0, frequencies[-1] + SPREAD_BAND, SPREAD_BAND)
    gain_dB = np.interp(frequencies, centres, rng.normal(0.0, SPREAD_PER_BAND, len(centres)))
    return np.fft.irfft(spectrum * 10.0 ** (gain_dB / 20.0), n=len(signal))


def noise_free(model, effects: dict[str, float], unit: dict) -> tuple[dict, np.ndarray]:
    """The nominal unit's fv table and PSD levels with ``effects`` hidden, without noise."""
    from acausal.procedures.nvh import psd_read_out

    _, overrides, nvh_overrides = generator_tree(effects, _values(model, unit))
    table, record = simulate(model, {**unit, **overrides}, {**unit, **nvh_overrides})
    return table, psd_read_out(record["acceleration"], SAMPLE_RATE)


def effect_gap(model, effects: dict[str, float], unit, baseline) -> float:
    """The gap (√ mean z²) the hidden effects alone make on noise-free data of the nominal unit.

    ``baseline`` is :func:`noise_free` of the generator at its null magnitudes.
    """
    table, levels = noise_free(model, effects, unit)
    z = [
        (f - b) / (FORCE_NOISE * f)
        for d in ("rebound", "compression")
        for f, b in zip(table[d], baseline[0][d], strict=True)
    ]
    z += list((levels - baseline[1]) / 1.5)
    return float(np.sqrt(np.mean(np.square(z))))


def magnitude_for(model, effect, target, unit, baseline) -> tuple[float, float]:
    """The generator's magnitude whose effect-alone gap is ``target``, and that gap.

    The top of the effect's range when even it falls short: said in the summary.
    """
    low, high = MAGNITUDES[effect]
    largest = effect_gap(model, {effect: high}, unit, baseline)
    if largest < target:
        return high, largest
    for _ in range(8):
        middle = 0.5 * (low + high)
        low, high = (
            (middle, high)
            if effect_gap(model, {effect: middle}, unit, baseline) < target
            else (low, middle)
        )
    return 0.5 * (low + high), effect_gap(model, {effect: 0.5 * (low + high)}, unit, baseline)


def scenario_magnitudes(scenario: str, magnitude_class: str, out: Path) -> tuple[dict, float]:
    """``({effect: magnitude}, effect-alone gap)`` of a scenario at a class.

    Each effect at its own class magnitude (bisection, kept in ``out/magnitudes.json``
    so that a resumed or distributed benchmark does not bisect again); a pair's gap is
    that of both together.
    """
    from acausal.files import write_atomically

    effects = hidden(scenario)
    if not effects:
        return {}, 0.0
    cache_file = out / "magnitudes.json"
    cache = json.loads(cache_file.read_text()) if cache_file.exists() else {}

    def kept(key, compute):
        if key not in cache:
            cache[key] = compute()
            write_atomically(cache_file, json.dumps(cache, indent=1))
        return cache[key]

    def bisected(effect):
        def compute():
            model = generator_model(effect)
            unit, _, _ = case2_unit(model)
            null = noise_free(model, {effect: MAGNITUDES[effect][0]}, unit)
            return magnitude_for(model, effect, TARGET_GAPS[magnitude_class], unit, null)

        return kept(f"{effect}/{magnitude_class}", compute)

    if len(effects) == 1:
        magnitude, alone = bisected(effects[0])
        return {effects[0]: magnitude}, alone

    def pair():
        magnitudes = {effect: bisected(effect)[0] for effect in effects}
        model = generator_model(scenario)
        unit, _, _ = case2_unit(model)
        nulls = {effect: MAGNITUDES[effect][0] for effect in effects}
        return magnitudes, effect_gap(model, magnitudes, unit, noise_free(model, nulls, unit))

    magnitudes, alone = kept(f"{scenario}/{magnitude_class}", pair)
    return magnitudes, alone


def write_measurement_yaml(folder: Path, tests: list[dict]) -> None:
    """``measurement.yaml`` of the case-2 unit on the rig with ``tests``, in ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    data = yaml.safe_load(CASE2.read_text())
    data["assembly"] = str(ON_RIG)
    data["design"]["design_space"] = str(REPOSITORY / "catalogs" / data["design"]["design_space"])
    data["repeatability"] = {"force_percent": 100 * FORCE_NOISE, "psd_dB": PSD_REPEAT_SPREAD}
    data["tests"] = tests
    (folder / "measurement.yaml").write_text(yaml.safe_dump(data, sort_keys=False))


def write_record(path: Path, record: dict) -> None:
    """A time-series CSV: one column per signal of ``record``, its name in the header."""
    columns = list(record)
    rows = np.column_stack([record[c] for c in columns])
    np.savetxt(path, rows, delimiter=",", header=",".join(columns), comments="")


def write_measurement_set(folder: Path, table: dict, record: dict) -> None:
    """The fast tier's set: the fv points table and the NVH record."""
    from acausal.procedures.force_velocity import write_force_velocity_csv

    write_measurement_yaml(
        folder,
        [
            {"file": "fv_points.csv", "procedure": "fv_points"},
            {"file": "nvh.csv", "procedure": "nvh", "duration": NVH_DURATION},
        ],
    )
    write_force_velocity_csv({**table, "velocity": list(VELOCITIES)}, folder / "fv_points.csv")
    write_record(folder / "nvh.csv", record)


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


def one_run(scenario, magnitude_class, magnitudes, alone_gap, seed, folder, workers, threshold):
    """Generate one measurement set in ``folder`` and diagnose it blind at ``threshold``.

    Returns ``(run, report)``: what the benchmark keeps of it, and the diagnosis report.
    """
    from acausal.diagnose import load_measurement_set
    from acausal.diagnose.diagnosis import diagnose

    register_generators()
    model = generator_model(scenario)
    rng = np.random.default_rng(seed)
    truth, nuisance, force_gain, displacement_gain = drawn_unit(model, rng)
    _, overrides, nvh_overrides = generator_tree(magnitudes, _values(model, truth))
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
    acceleration = repeat_spread(record["acceleration"], SAMPLE_RATE, rng)
    spread = ACCELERATION_NOISE * float(np.std(acceleration))
    record["acceleration"] = acceleration + rng.normal(0.0, spread, len(record["time"]))
    write_measurement_set(folder, table, record)
    began = time.perf_counter()
    measurement = load_measurement_set(folder)
    report = diagnose(measurement, workers=workers, acceptance_threshold=threshold)
    seconds = time.perf_counter() - began
    true_gap = true_model_gap(
        model,
        measurement,
        ({**truth, **overrides}, {**truth, **nvh_overrides}),
        force_gain,
        displacement_gain,
    )
    step1 = [e for e in report["effects"] if e["fitted"] and e["step"] == 1]
    fitted = sorted(step1, key=lambda e: -e["evidence"])
    # The effects ranked: a released tolerance competes with them, but is not one.
    screened = [
        c["name"]
        for c in report["screening"][0]["candidates"]
        if c["name"] not in {e["name"] for e in fitted} and not c["name"].startswith(RELEASE_PREFIX)
    ]
    ranking = [e["name"] for e in fitted if e["kind"] == "effect"] + screened
    effects = hidden(scenario)
    run = {
        "effect": scenario,
        "class": magnitude_class if effects else "-",
        "magnitudes": magnitudes,
        "effect_alone_gap": alone_gap,
        "seed": seed,
        "nuisance": nuisance,
        "force_gain": force_gain,
        "displacement_gain": displacement_gain,
        "acceptance_threshold": threshold,
        "verdict": report["verdict"],
        "ranking": ranking,
        "rank_of_truth": ranking.index(effects[0]) + 1
        if len(effects) == 1 and effects[0] in ranking
        else None,
        "screening": report["screening"][0]["candidates"],
        # What re-judging at another τ needs: every rule but the threshold's, per candidate.
        "fitted": {
            e["name"]: {
                "delta_nll": e["delta_nll"],
                "evidence": e["evidence"],
                "passes_other_rules": e["delta_bic"] > 0
                and not e["at_bound"]
                and not e["null_in_interval"]
                and not e["within_spec"],
                "parameters": e["parameters"],
            }
            for e in fitted
        },
        "gap_before": report["gap_before"],
        "gap_after": report["gap_after"],
        # The generator itself at the truth, gains included: the best any model can do.
        "gap_true_model": true_gap,
        "shrink": report["shrink"],
        "shrink_true_model": report["gap_before"] / true_gap,
        "seconds": seconds,
    }
    return run, report


def true_model_gap(model, measurement, parameters, force_gain, displacement_gain) -> float:
    """√(mean z²) of the generator at the truth over the measurement set's calibration cells.

    ``parameters`` are the sine tests' and the NVH record's (the oil may have warmed).
    """
    from acausal.diagnose.calibrate import observations_of
    from acausal.diagnose.diagnosis import predicted_cells
    from acausal.diagnose.localise import gap

    observations = observations_of(measurement)
    gains = (1.0 / (1.0 + displacement_gain), 1.0 + force_gain)
    sines = predicted_cells(model, parameters[0], observations.select(spectra=[]), *gains)
    nvh = predicted_cells(model, parameters[1], observations.select(points=[]))
    return gap(sines + nvh)


# The frozen benchmark (sim2real.md §5): its scenarios and sizes.
LIBRARY_EFFECTS = tuple(e for e in MAGNITUDES if e not in ("piston_bypass", "beyond_spec"))
# S2: the pairs whose signatures overlap most.
PAIRS = (
    "friction+mount_hysteresis",
    "cavitation+thermal",
    "aeration+valve_inertia",
    "friction+thermal",
    "mount_hysteresis+rig_compliance",
    "cavitation+aeration",
)
OUT_OF_LIBRARY = ("piston_bypass",)
FROZEN_RUNS = 20  # per scenario and class
FROZEN_NULL_RUNS = 120  # the first half freezes τ, the second measures the false positives
# The generator's magnitude and the candidate's parameter that mean the same thing.
COMPARABLE = {
    "friction": "friction.coulomb",
    "cavitation": "cavitation.charge_loss",
    "mount_hysteresis": "mount_hysteresis.coulomb",
    "valve_inertia": "valve_inertia.stack_period",
}


def frozen_jobs(runs: int, null_runs: int) -> list[tuple[str, str, int]]:
    """``(scenario, class, index)`` of the frozen benchmark, the null runs first."""
    jobs = [("null", "-", index) for index in range(null_runs)]
    for effect in LIBRARY_EFFECTS:
        jobs += [(effect, c, i) for c in TARGET_GAPS for i in range(runs)]
    for scenario in (*PAIRS, *OUT_OF_LIBRARY, "beyond_spec"):
        jobs += [(scenario, "medium", i) for i in range(runs)]
    return jobs


def seed_of(scenario: str, magnitude_class: str, index: int, base: int) -> int:
    return base + 1000 * index + zlib.crc32(f"{scenario}/{magnitude_class}".encode()) % 997


def best_gain(run: dict) -> float:
    """The held-out evidence of the step-1 candidate credited if there were no threshold."""
    gains = [f["evidence"] for f in run["fitted"].values() if f.get("passes_other_rules")]
    return max(gains, default=-math.inf)


def correct(run: dict) -> bool:
    """Whether the diagnosis concluded what the scenario hid (sim2real.md §5's criteria)."""
    effects, verdict = hidden(run["effect"]), run["verdict"]
    if not effects:
        return not verdict["accepted"] and not verdict.get("out_of_spec")
    if run["effect"] in OUT_OF_LIBRARY:
        return verdict["status"] == "unexplained"
    if run["effect"] == "beyond_spec":
        return verdict["status"] == "tolerance_out_of_spec" and BEYOND_SPEC_PATH in verdict.get(
            "out_of_spec", []
        )
    if len(effects) > 1:
        return set(verdict["accepted"]) == set(effects)
    return verdict["accepted"][:1] == [effects[0]]


def in_top3(run: dict) -> bool | None:
    """Every hidden library effect among the three best-ranked candidates (None: not asked)."""
    effects = hidden(run["effect"])
    if not effects or run["effect"] in OUT_OF_LIBRARY or run["effect"] == "beyond_spec":
        return None
    return set(effects) <= set(run["ranking"][:3])


def parameter_error(run: dict) -> float | None:
    """Relative error of the recovered parameter, on a correct single-effect hit."""
    effects = hidden(run["effect"])
    if len(effects) != 1 or effects[0] not in COMPARABLE or not correct(run):
        return None
    fitted = run["fitted"][effects[0]]["parameters"][COMPARABLE[effects[0]]]
    truth = run["magnitudes"][effects[0]]
    return abs(fitted - truth) / truth


def shrink_efficiency(run: dict) -> float:
    """(G0 − Gk)/(G0 − G_true): the share of what the true model closes that the diagnosis closed."""
    possible = run["gap_before"] - run["gap_true_model"]
    return (run["gap_before"] - run["gap_after"]) / possible if possible > 0 else math.nan


def _median(values) -> float:
    values = [v for v in values if v is not None and not math.isnan(v)]
    return float(np.median(values)) if values else math.nan


def summary(runs: list[dict], null_runs: int) -> str:
    """The rates table, τ's provenance and the confusion matrix."""
    threshold = frozen_threshold(runs, null_runs)
    lines = [
        f"τ frozen from the first {null_runs // 2} null runs' best held-out evidence: "
        + (f"{threshold:.2f}" if threshold is not None else "not yet (too few null runs)"),
        "",
        "| scenario | class | τ | effect-alone gap | runs | correct | top-3 | first accepted "
        "| parameter error (median) | shrink efficiency (median) | s/run |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    groups = dict.fromkeys((r["effect"], r["class"]) for r in runs)
    for scenario, magnitude_class in groups:
        mine = [r for r in runs if (r["effect"], r["class"]) == (scenario, magnitude_class)]
        if scenario == "null":
            calibrating = [r for r in mine if r["index"] < null_runs // 2]
            parts = {
                "null (freezes τ)": calibrating,
                "null (tests τ)": [r for r in mine if r not in calibrating],
            }
        else:
            parts = {scenario: mine}
        for label, group in parts.items():
            if group:
                lines.append(_row(label, magnitude_class, group))
    return "\n".join(lines) + "\n\nFirst effect accepted:\n\n" + confusion(runs)


def _row(label: str, magnitude_class: str, group: list[dict]) -> str:
    thresholds = ", ".join(f"{t:g}" for t in sorted({r["acceptance_threshold"] for r in group}))
    alone = group[0].get("effect_alone_gap", math.nan)
    # Below the weak class even at the top of its range: not a detection test.
    below = " (below weak)" if 0 < alone < TARGET_GAPS["weak"] else ""
    top3 = [t for t in (in_top3(r) for r in group) if t is not None]
    first = [_first_accepted(r) for r in group]
    counts = ", ".join(f"{name} {first.count(name)}" for name in dict.fromkeys(first))
    error = _median(parameter_error(r) for r in group)
    efficiency = _median(shrink_efficiency(r) for r in group)
    return (
        f"| {label} | {magnitude_class} | {thresholds} "
        f"| {'–' if label.startswith('null') else f'{alone:.2f}{below}'} | {len(group)} "
        f"| {rate(sum(correct(r) for r in group), len(group))} "
        f"| {rate(sum(top3), len(top3)) if top3 else '–'} | {counts} "
        f"| {'–' if math.isnan(error) else f'{100 * error:.0f} %'} "
        f"| {'–' if math.isnan(efficiency) else f'{efficiency:.2f}'} "
        f"| {np.mean([r['seconds'] for r in group]):.0f} |"
    )


def frozen_threshold(runs: list[dict], null_runs: int) -> float | None:
    """τ from the first half of the null runs, once all of them are in (else None)."""
    calibrating = [r for r in runs if r["effect"] == "null" and r["index"] < null_runs // 2]
    if null_runs < 2 or len(calibrating) < null_runs // 2:
        return None
    return null_threshold(best_gain(r) for r in calibrating)


def _first_accepted(run: dict) -> str:
    """The effect a run credited first, or ``"none"``."""
    return run["verdict"]["accepted"][0] if run["verdict"]["accepted"] else "none"


def confusion(runs: list[dict]) -> str:
    """Rows: the hidden scenario; columns: the first effect accepted (or none); counts."""
    hidden_scenarios = list(dict.fromkeys(r["effect"] for r in runs))
    credited = sorted({_first_accepted(r) for r in runs} - {"none"}) + ["none"]
    lines = [
        "| hidden \\ first accepted | " + " | ".join(credited) + " |",
        "|---|" + "---:|" * len(credited),
    ]
    for scenario in hidden_scenarios:
        first = [_first_accepted(r) for r in runs if r["effect"] == scenario]
        lines.append(f"| {scenario} | " + " | ".join(str(first.count(c)) for c in credited) + " |")
    return "\n".join(lines)


class Benchmark:
    """The runs of one output folder: kept in ``runs.json`` as each finishes, so a run resumes."""

    def __init__(self, out: Path, base_seed: int):
        self.out, self.base_seed = out, base_seed
        out.mkdir(parents=True, exist_ok=True)
        self.file = out / "runs.json"
        self.runs = json.loads(self.file.read_text()) if self.file.exists() else []

    def key(self, job) -> tuple:
        scenario, magnitude_class, index = job
        return (
            scenario,
            magnitude_class,
            seed_of(scenario, magnitude_class, index, self.base_seed),
        )

    def pending(self, jobs) -> list:
        done = {(r["effect"], r["class"], r["seed"]) for r in self.runs}
        return [job for job in jobs if self.key(job) not in done]

    def folder(self, job) -> Path:
        scenario, magnitude_class, seed = self.key(job)
        return self.out / f"{scenario}_{magnitude_class}_{seed}"

    def arguments(self, job, workers: int, threshold: float) -> tuple:
        """``one_run``'s arguments for a job (the magnitudes bisected here, once)."""
        scenario, magnitude_class, seed = self.key(job)
        magnitudes, alone = scenario_magnitudes(scenario, magnitude_class, self.out)
        folder = self.folder(job)
        return scenario, magnitude_class, magnitudes, alone, seed, folder, workers, threshold

    def record(self, job, run: dict, report: dict) -> None:
        from acausal.files import write_atomically

        run["index"] = job[2]
        folder = self.folder(job)
        folder.mkdir(parents=True, exist_ok=True)
        write_atomically(folder / "diagnosis.json", json.dumps(report, indent=1))
        self.runs.append(run)
        write_atomically(self.file, json.dumps(self.runs, indent=1))
        print(
            f"{run['effect']} {run['class']} seed {run['seed']}: {run['verdict']['status']} "
            f"{run['verdict']['accepted']}, ranking {run['ranking'][:3]}, {run['seconds']:.0f} s",
            file=sys.stderr,
        )

    def execute(self, jobs, threshold: float, workers: int, client=None) -> None:
        jobs = self.pending(jobs)
        if client is None:
            for job in jobs:
                self.record(job, *one_run(*self.arguments(job, workers, threshold)))
            return
        from distributed import as_completed

        futures = {
            client.submit(_run_on_worker, self.arguments(job, 1, threshold), pure=False): job
            for job in jobs
        }
        for future in as_completed(futures):
            self.record(futures[future], *future.result())


def _run_on_worker(arguments) -> tuple[dict, dict]:
    """One run on a cluster worker: its measurement set in a folder of the worker's own."""
    import tempfile

    *head, _, workers, threshold = arguments
    with tempfile.TemporaryDirectory() as folder:
        return one_run(*head, Path(folder), workers, threshold)


def source_hash() -> str:
    """A hash of the code and data a run depends on: the cluster's workers must match it."""
    import hashlib

    digest = hashlib.sha256()
    for folder in ("acausal", "components", "bench", "assemblies", "catalogs"):
        for path in sorted((REPOSITORY / folder).rglob("*")):
            if path.suffix in (".py", ".yaml", ".csv"):
                digest.update(str(path.relative_to(REPOSITORY)).encode())
                digest.update(path.read_bytes())
    return digest.hexdigest()


def cluster(address: str):
    """A client on the scheduler at ``address`` whose workers run this very code."""
    from acausal.optimise.cluster import open_client

    client = open_client(address)
    mine = source_hash()
    try:
        theirs = client.run(source_hash)
    except Exception as error:  # the worker cannot even import this bench
        raise SystemExit(
            f"--dask {address}: a worker cannot run the bench ({error}); start the workers "
            "from a clone of this repository at the same commit: PYTHONPATH=$PWD dask worker "
            f"{address}"
        ) from None
    stale = [worker for worker, value in theirs.items() if value != mine]
    if stale:
        raise SystemExit(
            f"--dask {address}: workers {stale} run other code than this driver; check out "
            "the same commit there"
        )
    return client


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", default="null," + ",".join(MAGNITUDES))
    parser.add_argument("--runs", type=int, default=None, help="runs per scenario and class")
    parser.add_argument("--magnitude", default="medium", choices=sorted(TARGET_GAPS))
    parser.add_argument(
        "--frozen",
        action="store_true",
        help="the whole protocol: every scenario and class, τ frozen from the first half "
        f"of the null runs ({FROZEN_RUNS} runs each, {FROZEN_NULL_RUNS} null: see --runs, "
        "--null-runs)",
    )
    parser.add_argument("--null-runs", type=int, default=None, help="null runs of --frozen")
    parser.add_argument("--threshold", type=float, default=None, help="τ for ad hoc runs")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--dask", metavar="ADDRESS", help="run on a Dask cluster's workers")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="out/monotube_validation")
    arguments = parser.parse_args()
    from acausal.diagnose.diagnosis import ACCEPTANCE_THRESHOLD
    from acausal.files import write_atomically

    register_generators()
    benchmark = Benchmark(Path(arguments.out), arguments.seed)
    client = cluster(arguments.dask) if arguments.dask else None
    runs = arguments.runs or (FROZEN_RUNS if arguments.frozen else 1)
    null_runs = arguments.null_runs or (FROZEN_NULL_RUNS if arguments.frozen else 0)
    if arguments.frozen:
        jobs = frozen_jobs(runs, null_runs)
        calibrating = [job for job in jobs if job[0] == "null" and job[2] < null_runs // 2]
        # Their step-1 evidence does not depend on τ: they run at the provisional one.
        benchmark.execute(calibrating, ACCEPTANCE_THRESHOLD, arguments.workers, client)
        threshold = frozen_threshold(benchmark.runs, null_runs)
        if threshold is None:
            raise SystemExit("τ cannot be frozen: --null-runs must be at least 2")
        write_atomically(
            benchmark.out / "threshold.json",
            json.dumps({"evidence": threshold, "null_runs": null_runs // 2}),
        )
        rest = [job for job in jobs if job not in calibrating]
        benchmark.execute(rest, threshold, arguments.workers, client)
    else:
        frozen_file = benchmark.out / "threshold.json"
        threshold = arguments.threshold
        if threshold is None:
            threshold = (
                json.loads(frozen_file.read_text())["evidence"]
                if frozen_file.exists()
                else ACCEPTANCE_THRESHOLD
            )
        jobs = [
            (scenario, "-" if scenario == "null" else arguments.magnitude, index)
            for scenario in arguments.scenarios.split(",")
            for index in range(runs)
        ]
        benchmark.execute(jobs, threshold, arguments.workers, client)
    print(summary(benchmark.runs, null_runs))


if __name__ == "__main__":
    main()
