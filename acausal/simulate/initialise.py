"""Consistent initial values, chosen deterministically and explained.

1. Start values are read from the model: a scalar start is the initial condition
   of a variable the compiler selected as a state, and a Newton guess otherwise.
2. The mode (set of states) is the best-conditioned one at the start values.
3. Variables declared ``fixed`` that are not states are honoured by freeing as
   many states (those best able to move them, by column-pivoted QR of the
   sensitivity) and solving for them; ``initial: steady_state`` instead solves
   for all states with every state derivative zero.
4. Every other variable then follows from the states (the generated code solves
   the algebraic and torn blocks), so an inconsistent guess is simply corrected.

The report lists which start values were used as fixed, which were freed (by index
reduction or for a fixed condition) and which were inconsistent and changed.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from acausal.compile.signatures import BLOCK_NOT_CONVERGED, BLOCK_SINGULAR
from acausal.errors import InitialisationError

NEWTON_ITERATIONS = 50


def initial_state(model, p: np.ndarray, tab: np.ndarray, start_time: float):
    """Return ``(mode, x0, work, report)`` for a simulation starting at ``start_time``."""
    meta = model.metadata
    module = model.module
    n_values = len(meta["values"])
    guesses = np.array([0.0 if s is None else float(s) for s in meta["value_start"]])
    work = np.zeros(meta["work_size"])
    for work_index, value_index in meta["guess_slots"]:
        work[work_index] = guesses[value_index]
    values = guesses.copy()
    mode = int(module.select_mode(-1, start_time, np.zeros(model.n_states), p, tab, work, values))
    state_values = model.state_map[mode]
    x0 = guesses[state_values].copy()

    def observe(x):
        out = np.zeros(n_values)
        status = module.observe(mode, start_time, np.ascontiguousarray(x), p, tab, work, out)
        return status, out

    fixed = [
        i
        for i in range(n_values)
        if meta["value_fixed"][i]
        and meta["value_start"][i] is not None
        and i not in set(state_values.tolist())
    ]
    freed_for_fixed = []
    if meta["initial"] == "steady_state":
        x0 = _steady_state(module, mode, start_time, x0, p, tab, work, meta, model)
    elif fixed:
        x0, freed_for_fixed = _honour_fixed(observe, x0, fixed, guesses, state_values, meta)

    status, values = observe(x0)
    if status != 0:
        raise InitialisationError(
            f"{meta['title']}: {describe_model_status(meta, status)} at the start values",
            hint="give start values closer to a solution to the variables named, "
            "or check the equations named for a contradiction",
        )
    report = _report(meta, mode, state_values, x0, values, fixed, freed_for_fixed)
    return mode, np.ascontiguousarray(x0), work, report


def describe_model_status(meta: dict, status: int) -> str:
    """What a nonzero status of the generated code means, naming the block at fault."""
    blocks = meta.get("implicit_blocks", [])
    for base, what in ((BLOCK_SINGULAR, "is singular"), (BLOCK_NOT_CONVERGED, "did not converge")):
        if base <= status < base + len(blocks):
            block = blocks[status - base]
            return (
                f"the Newton solve for {', '.join(block['variables'])} {what} "
                f"(equations: {'; '.join(block['equations'][:4])})"
            )
    return f"the model cannot be evaluated (status {status})"


def _honour_fixed(observe, x0, fixed, guesses, state_values, meta):
    """Free as many states as there are fixed non-state variables and solve for them."""
    target = guesses[fixed]
    scale = np.array([meta["value_nominal"][i] for i in fixed])
    x = x0.copy()

    def residual(x):
        status, values = observe(x)
        if status != 0:
            raise InitialisationError(
                f"the model cannot be evaluated at the start values of {meta['title']}"
            )
        return (values[fixed] - target) / scale

    sensitivity = _finite_difference(residual, x, meta, state_values)
    state_fixed = np.array([meta["value_fixed"][i] for i in state_values])
    # Prefer to free states whose start is not fixed: weight their columns up.
    weights = np.where(state_fixed, 1e-6, 1.0)
    _, _, order = scipy.linalg.qr(sensitivity * weights, pivoting=True)
    freed = sorted(order[: len(fixed)].tolist())
    for _ in range(NEWTON_ITERATIONS):
        r = residual(x)
        if np.max(np.abs(r)) < 1e-10:
            break
        jacobian = _finite_difference(residual, x, meta, state_values)[:, freed]
        step, *_ = np.linalg.lstsq(jacobian, -r, rcond=None)
        x[freed] += step
    else:
        names = ", ".join(meta["values"][i] for i in fixed)
        raise InitialisationError(
            f"cannot meet the fixed start values of {names} by moving the states "
            + ", ".join(meta["values"][state_values[j]] for j in freed),
            hint="the fixed start values may contradict each other or the model's constraints",
        )
    return x, [int(state_values[j]) for j in freed]


def _finite_difference(function, x, meta, state_values):
    base = function(x)
    jacobian = np.zeros((base.size, x.size))
    for j in range(x.size):
        h = 1e-7 * max(abs(x[j]), meta["value_nominal"][state_values[j]])
        shifted = x.copy()
        shifted[j] += h
        jacobian[:, j] = (function(shifted) - base) / h
    return jacobian


def _steady_state(module, mode, t, x0, p, tab, work, meta, model):
    """Solve der(x) = 0 for the states (Gauss-Newton with least-squares steps)."""
    x = x0.copy()
    n = x.size
    derivative = np.zeros(n)
    jacobian = np.zeros((n, n))
    dfdt = np.zeros(n)
    scale = np.array([meta["value_nominal"][i] for i in model.state_map[mode]])
    for _ in range(NEWTON_ITERATIONS):
        if module.rhs(mode, t, x, p, tab, work, derivative) != 0:
            raise InitialisationError(
                f"steady state of {meta['title']}: the model cannot be evaluated"
            )
        if np.max(np.abs(derivative) / scale) < 1e-10:
            return x
        if module.jac(mode, t, x, p, tab, work, jacobian, dfdt) != 0:
            raise InitialisationError(
                f"steady state of {meta['title']}: the Jacobian cannot be evaluated"
            )
        step, *_ = np.linalg.lstsq(jacobian, -derivative, rcond=None)
        x = x + step
    worst = int(np.argmax(np.abs(derivative) / scale))
    raise InitialisationError(
        f"no steady state found for {meta['title']}: der({meta['modes'][mode]['states'][worst]}) "
        f"stays at {derivative[worst]:.3g}",
        hint="the inputs at t = 0 may drive the system away, or start values are far from equilibrium",
    )


def _report(meta, mode, state_values, x0, values, fixed, freed_for_fixed) -> dict:
    names = meta["values"]
    states = set(state_values.tolist())
    used_as_fixed = [
        {"variable": names[i], "value": float(values[i])}
        for i in state_values.tolist()
        if i not in freed_for_fixed and meta["initial"] != "steady_state"
    ] + [{"variable": names[i], "value": float(values[i])} for i in fixed]
    freed, changed = [], []
    for i, start in enumerate(meta["value_start"]):
        if start is None or not meta["value_user"][i]:
            continue
        value = float(values[i])
        tolerance = 1e-6 * (abs(start) + meta["value_nominal"][i])
        if i in freed_for_fixed or (i not in states and i not in fixed):
            freed.append(
                {
                    "variable": names[i],
                    "start": start,
                    "value": value,
                    "reason": "freed to meet a fixed start value"
                    if i in freed_for_fixed
                    else "not a state after index reduction: start value used as a guess",
                }
            )
        if abs(value - start) > tolerance:
            changed.append({"variable": names[i], "start": start, "value": value})
    return {
        "mode": mode,
        "states": meta["modes"][mode]["states"],
        "fixed": used_as_fixed,
        "freed": freed,
        "changed": changed,
        "initial": meta["initial"],
    }
