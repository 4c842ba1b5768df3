"""Shim stress programme: peak bending stress per stack and a Basquin fatigue life.

The force–velocity programme is run at 1.5, 2.0 and 2.5 m/s keeping the outputs
``shim_stress_rebound`` and ``shim_stress_compression`` [Pa] over the evaluated
cycle. For each stack: σ_peak = max over the cycle, σ_pre = min over the cycle
(the stress at rest, from the preload), σ_a = (σ_peak − σ_pre)/2,
σ_m = (σ_peak + σ_pre)/2, Goodman mean-stress correction
σ_ar = σ_a / (1 − σ_m/σ_u), Basquin life N = (σ_ar / σ_f')^(1/b) cycles.

Default material constants are ASSUMED, not measured: 51CrV4 spring steel,
σ_f' = 2000 MPa, b = −0.1, σ_u = 1800 MPa. A life is ``None`` when infinite
(no stress amplitude) and 0 when σ_m ≥ σ_u.
"""

from __future__ import annotations

from acausal.procedures import force_velocity as fv
from acausal.procedures import signals

STRESS_VELOCITIES = (1.5, 2.0, 2.5)
FATIGUE_STRENGTH_COEFFICIENT = 2000.0  # MPa, assumed (51CrV4)
FATIGUE_STRENGTH_EXPONENT = -0.1  # assumed
ULTIMATE_STRENGTH = 1800.0  # MPa, assumed
STACKS = {"rebound": "shim_stress_rebound", "compression": "shim_stress_compression"}


def basquin_life(
    peak_stress: float,
    preload_stress: float,
    fatigue_strength_coefficient: float = FATIGUE_STRENGTH_COEFFICIENT,
    fatigue_strength_exponent: float = FATIGUE_STRENGTH_EXPONENT,
    ultimate_strength: float = ULTIMATE_STRENGTH,
) -> float | None:
    """Cycles to failure from Basquin's curve with the Goodman correction (stresses in MPa).

    Returns ``None`` for an infinite life (zero amplitude), 0.0 if σ_m ≥ σ_u.
    """
    amplitude = 0.5 * (peak_stress - preload_stress)
    mean = 0.5 * (peak_stress + preload_stress)
    if amplitude <= 0:
        return None
    if mean >= ultimate_strength:
        return 0.0
    equivalent = amplitude / (1.0 - mean / ultimate_strength)
    return float((equivalent / fatigue_strength_coefficient) ** (1.0 / fatigue_strength_exponent))


def stress(
    model,
    parameters=None,
    velocities=STRESS_VELOCITIES,
    fatigue_strength_coefficient: float = FATIGUE_STRENGTH_COEFFICIENT,
    fatigue_strength_exponent: float = FATIGUE_STRENGTH_EXPONENT,
    ultimate_strength: float = ULTIMATE_STRENGTH,
    **force_velocity_options,
) -> dict:
    """Run the stress programme; return the JSON table (stresses in MPa, lives in cycles)."""
    signals.require_signals(model, ["force", "stroke", *STACKS.values()], "stress")
    result = fv.force_velocity(
        model,
        parameters,
        velocities=velocities,
        extra_outputs=tuple(STACKS.values()),
        **force_velocity_options,
    )
    table = {"velocity": [float(v) for v in velocities]}
    lives = {}
    for direction, output in STACKS.items():
        peaks, direction_lives = [], []
        for point in result.points:
            values = point.outputs[output] / 1e6
            peak, preload = float(values.max()), float(values.min())
            peaks.append(peak)
            direction_lives.append(
                basquin_life(
                    peak,
                    preload,
                    fatigue_strength_coefficient,
                    fatigue_strength_exponent,
                    ultimate_strength,
                )
            )
        table[f"{direction}_MPa"] = peaks
        lives[direction] = direction_lives
    table["life_cycles"] = lives
    return table
