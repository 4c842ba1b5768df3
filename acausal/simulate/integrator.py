"""Stiff ODE integrators compiled once, for every model, with numba.

:func:`integrate` runs a whole simulation inside compiled code. It receives the
model's four functions (``rhs``, ``jac``, ``observe``, ``select_mode``, see
:mod:`acausal.compile.signatures`) as first-class function arguments of fixed
type, so the integrator itself is compiled once per installation (numba
``cache=True``) and loaded from the cache for any model, also a new one in a new
process. Only the model's own functions are compiled per model.

Methods (argument ``method``):

``METHOD_RODAS4 = 0``
    Rodas4, the L-stable, stiffly accurate Rosenbrock method of order 4 with an
    embedded order-3 solution and an order-3 dense output (Hairer & Wanner, *Solving
    Ordinary Differential Equations II*, 2nd ed., Springer 1996, section IV.7, and
    their code ``rodas.f``).
``METHOD_TRBDF2 = 1``
    TR-BDF2, the one-step composite of a trapezoidal stage and a BDF2 stage of
    order 2, L-stable, as in MATLAB's ``ode23tb`` (Hosea & Shampine, "Analysis and
    implementation of TR-BDF2", *Appl. Numer. Math.* 20, 1996, 21-37), with a cubic
    Hermite dense output.
``METHOD_RODAS5P = 2``
    Rodas5P, an 8-stage, stiffly accurate Rosenbrock method of order 5 with an
    embedded order-4 solution and an order-4 dense output (Steinebach, "Construction
    of Rosenbrock-Wanner method Rodas5P and numerical benchmarks within the Julia
    differential equations package", *BIT Numer. Math.* 63, 2023, 27).

``DEFAULT_METHOD`` is Rodas4: on the 50-chamber hydraulic ladder benchmark
(``bench/ladder_handwritten.py``), whose square-root orifices are C¹ only, it reached a
given error in the least time from rtol 1e-3 down to 1e-6 (about 1.2-1.5 times faster
than Rodas5P, 1.5-2 times faster than TR-BDF2 at equal error); Rodas5P only wins below
an error of about 1e-6. TR-BDF2 continues with the solution whose error it estimates (no
local extrapolation), so its global error is many times rtol on long runs.

All methods use the exact Jacobian supplied by ``jac`` and an own dense LU
factorisation with partial pivoting; it skips the structural zeros outside the
band of the matrix, so banded Jacobians (chains) cost O(n b^2), not O(n^3).

Output is written on the fixed grid ``t_eval`` by dense output inside each step:
the step size is never clamped to the grid, only to the end time.

Error norm: RMS over the states of ``err_i / (atol_i + rtol * max(|x_i|, |x_new_i|))``.

Status codes (returned, and stored in ``stats[0]``): :data:`SUCCESS`,
:data:`MAX_STEPS`, :data:`STEP_TOO_SMALL`, :data:`MODEL_FAILURE`,
:data:`NON_FINITE`, :data:`INVALID_ARGUMENT`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numba
import numpy as np
from numba import types

from acausal.compile.signatures import (
    JAC_FUNCTION_TYPE,
    OBSERVE_FUNCTION_TYPE,
    RHS_FUNCTION_TYPE,
    SELECT_FUNCTION_TYPE,
    SELECT_SIGNATURE,
)

# ---------------------------------------------------------------------------------------
# Public constants
# ---------------------------------------------------------------------------------------

#: The integration reached the last time of ``t_eval``.
SUCCESS = 0
#: ``max_steps`` accepted plus rejected steps were taken before the end.
MAX_STEPS = 1
#: The step size fell below 16 machine epsilons of the time with the error test failing
#: (or the Newton iteration of TR-BDF2 not converging, or a singular iteration matrix).
STEP_TOO_SMALL = 2
#: ``rhs``, ``jac`` or ``observe`` returned a nonzero status at the initial point, at an
#: accepted point after a mode switch, at an output sample, or repeatedly until the step
#: size underflowed; or ``select_mode`` returned a mode outside ``state_map``.
MODEL_FAILURE = 3
#: NaN or infinity in the states (or in the derivatives) that shrinking the step did not
#: cure; ``stats[3]`` is the index of the first non-finite state.
NON_FINITE = 4
#: The arguments do not fit together (unknown method, wrong array lengths).
INVALID_ARGUMENT = 5

#: Names of the status codes, for messages.
STATUS_NAMES = {
    SUCCESS: "success",
    MAX_STEPS: "maximum number of steps reached",
    STEP_TOO_SMALL: "step size too small",
    MODEL_FAILURE: "model function failed",
    NON_FINITE: "non-finite state",
    INVALID_ARGUMENT: "invalid argument",
}

METHOD_RODAS4 = 0
METHOD_TRBDF2 = 1
METHOD_RODAS5P = 2
#: Method names by number.
METHOD_NAMES = {METHOD_RODAS4: "Rodas4", METHOD_TRBDF2: "TR-BDF2", METHOD_RODAS5P: "Rodas5P"}
#: The method used when none is given: fastest at equal achieved error on the ladder
#: benchmark from rtol 1e-3 to 1e-6 (see the module docstring, bench/ladder_handwritten.py).
DEFAULT_METHOD = METHOD_RODAS4

#: Length of the ``stats`` array and the meaning of each entry.
STATS_LENGTH = 12
STATS_FIELDS = (
    "status",
    "time_reached",
    "last_step_size",
    "worst_state",
    "accepted_steps",
    "rejected_steps",
    "rhs_calls",
    "jac_calls",
    "lu_factorisations",
    "mode_switches",
    "final_mode",
    "samples_written",
)
_STATUS, _TIME, _STEP, _WORST, _ACCEPTED, _REJECTED = 0, 1, 2, 3, 4, 5
_RHS_CALLS, _JAC_CALLS, _LU_COUNT, _SWITCHES, _MODE, _SAMPLES = 6, 7, 8, 9, 10, 11

# Step-size controller (Hairer & Wanner, rodas.f defaults): the new step is h / fac with
# fac = err^(1/q) / 0.9 clamped to [_FAC_MAX_GROW, _FAC_MAX_SHRINK] = [1/6, 5].
_SAFETY = 0.9
_FAC_MAX_SHRINK = 5.0  # a rejected error test shrinks h by at most a factor 5 ...
_FAC_MAX_GROW = 1.0 / 6.0  # ... and an accepted step grows h by at most 6
_FAILURE_SHRINK = 0.25  # shrink after a model failure, non-finite value or Newton failure
_EPS = 2.220446049250313e-16

# ---------------------------------------------------------------------------------------
# Coefficients
# ---------------------------------------------------------------------------------------
# Rosenbrock methods in the W-transformed form of rodas.f: with E = I / (gamma h) - J,
#   E k_i = f(t + alpha_i h, x + sum_j A_ij k_j) + h d_i df/dt + sum_j (C_ij / h) k_j,
# stage arguments of the last stages are the previous argument plus the previous k, the
# solution is x_new = arg_s + k_s and the error estimate is k_s (stiffly accurate).
# Dense output: x(theta) = (1 - theta) x + theta (x_new + (1 - theta) (K1 + theta (K2 +
# theta K3))) with K_m = sum_j H_mj k_j.

# Rodas4: Hairer & Wanner, rodas.f, subroutine ROCOE, METH = 1 (the same numbers appear in
# Numerical Recipes, 3rd ed., section 17.5.1, and in OrdinaryDiffEq.jl's Rodas4Tableau).
_RODAS4_GAMMA = 0.25
_r4_a51, _r4_a52, _r4_a53, _r4_a54 = (
    1.221224509226641,
    6.019134481288629,
    12.53708332932087,
    -0.6878860361058950,
)
_RODAS4_A = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [1.544, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.9466785280815826, 0.2557011698983284, 0.0, 0.0, 0.0, 0.0],
        [3.314825187068521, 2.896124015972201, 0.9986419139977817, 0.0, 0.0, 0.0],
        [_r4_a51, _r4_a52, _r4_a53, _r4_a54, 0.0, 0.0],
        [_r4_a51, _r4_a52, _r4_a53, _r4_a54, 1.0, 0.0],
    ]
)
_RODAS4_C = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [-5.6688, 0.0, 0.0, 0.0, 0.0, 0.0],
        [-2.430093356833875, -0.2063599157091915, 0.0, 0.0, 0.0, 0.0],
        [-0.1073529058151375, -9.594562251023355, -20.47028614809616, 0.0, 0.0, 0.0],
        [7.496443313967647, -10.24680431464352, -33.99990352819905, 11.70890893206160, 0.0, 0.0],
        [
            8.083246795921522,
            -7.981132988064893,
            -31.52159432874371,
            16.31930543123136,
            -6.058818238834054,
            0.0,
        ],
    ]
)
_RODAS4_ALPHA = np.array([0.0, 0.386, 0.21, 0.63, 1.0, 1.0])
_RODAS4_D = np.array([0.25, -0.1043, 0.1035, -0.0362, 0.0, 0.0])
_RODAS4_H = np.array(
    [
        [
            10.12623508344586,
            -7.487995877610167,
            -34.80091861555747,
            -7.992771707568823,
            1.025137723295662,
            0.0,
        ],
        [
            -0.6762803392801253,
            6.087714651680015,
            16.43084320892478,
            24.76722511418386,
            -6.594389125716872,
            0.0,
        ],
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    ]
)

# Rodas5P: Steinebach, BIT Numer. Math. 63 (2023) 27; the numbers as in OrdinaryDiffEq.jl's
# Rodas5PTableau (same W-transformed form: stage 7 = stage 6 + k6, stage 8 = stage 7 + k7).
_RODAS5P_GAMMA = 0.21193756319429014
_r5_row6 = [
    -7.502846399306121,
    2.561846144803919,
    -11.627539656261098,
    -0.18268767659942256,
    0.030198172008377946,
]
_RODAS5P_A = np.zeros((8, 8))
_RODAS5P_A[1, :1] = [3.0]
_RODAS5P_A[2, :2] = [2.849394379747939, 0.45842242204463923]
_RODAS5P_A[3, :3] = [-6.954028509809101, 2.489845061869568, -10.358996098473584]
_RODAS5P_A[4, :4] = [
    2.8029986275628964,
    0.5072464736228206,
    -0.3988312541770524,
    -0.04721187230404641,
]
_RODAS5P_A[5, :5] = _r5_row6
_RODAS5P_A[6, :6] = _r5_row6 + [1.0]
_RODAS5P_A[7, :7] = _r5_row6 + [1.0, 1.0]
_RODAS5P_C = np.zeros((8, 8))
_RODAS5P_C[1, :1] = [-14.155112264123755]
_RODAS5P_C[2, :2] = [-17.97296035885952, -2.859693295451294]
_RODAS5P_C[3, :3] = [147.12150275711716, -1.41221402718213, 71.68940251302358]
_RODAS5P_C[4, :4] = [
    165.43517024871676,
    -0.4592823456491126,
    42.90938336958603,
    -5.961986721573306,
]
_RODAS5P_C[5, :5] = [
    24.854864614690072,
    -3.0009227002832186,
    47.4931110020768,
    5.5814197821558125,
    -0.6610691825249471,
]
_RODAS5P_C[6, :6] = [
    30.91273214028599,
    -3.1208243349937974,
    77.79954646070892,
    34.28646028294783,
    -19.097331116725623,
    -28.087943162872662,
]
_RODAS5P_C[7, :7] = [
    37.80277123390563,
    -3.2571969029072276,
    112.26918849496327,
    66.9347231244047,
    -40.06618937091002,
    -54.66780262877968,
    -9.48861652309627,
]
_RODAS5P_ALPHA = np.array(
    [
        0.0,
        0.6358126895828704,
        0.4095798393397535,
        0.9769306725060716,
        0.4288403609558664,
        1.0,
        1.0,
        1.0,
    ]
)
_RODAS5P_D = np.array(
    [
        0.21193756319429014,
        -0.42387512638858027,
        -0.3384627126235924,
        1.8046452872882734,
        2.325825639765069,
        0.0,
        0.0,
        0.0,
    ]
)
_RODAS5P_H = np.array(
    [
        [
            25.948786856663858,
            -2.5579724845846235,
            10.433815404888879,
            -2.3679251022685204,
            0.524948541321073,
            1.1241088310450404,
            0.4272876194431874,
            -0.17202221070155493,
        ],
        [
            -9.91568850695171,
            -0.9689944594115154,
            3.0438037242978453,
            -24.495224566215796,
            20.176138334709044,
            15.98066361424651,
            -6.789040303419874,
            -6.710236069923372,
        ],
        [
            11.419903575922262,
            2.8879645146136994,
            72.92137995996029,
            80.12511834622643,
            -52.072871366152654,
            -59.78993625266729,
            -0.15582684282751913,
            4.883087185713722,
        ],
    ]
)

# TR-BDF2 (Hosea & Shampine 1996): gamma = 2 - sqrt(2) puts the trapezoidal stage at
# t + gamma h; both stages then share the iteration matrix I - d h J with d = gamma / 2.
# BDF2 stage: x_new - d h f(x_new) = (1 - w) x + w z with w = 1 / (gamma (2 - gamma)).
# The local error is C h^3 x''' with C = (-3 gamma^2 + 4 gamma - 2) / (12 (2 - gamma));
# h^3 x''' is estimated from the quadratic through f at t, t + gamma h and t + h, and the
# estimate is filtered through (I - d h J)^-1 for stiff components, as in ode23tb.
_TRBDF2_GAMMA = 2.0 - math.sqrt(2.0)
_TRBDF2_D = _TRBDF2_GAMMA / 2.0
_TRBDF2_W = 1.0 / (_TRBDF2_GAMMA * (2.0 - _TRBDF2_GAMMA))
_TRBDF2_ERROR_CONSTANT = (-3.0 * _TRBDF2_GAMMA**2 + 4.0 * _TRBDF2_GAMMA - 2.0) / (
    12.0 * (2.0 - _TRBDF2_GAMMA)
)
_TRBDF2_E0 = 2.0 * _TRBDF2_ERROR_CONSTANT / _TRBDF2_GAMMA
_TRBDF2_EG = -2.0 * _TRBDF2_ERROR_CONSTANT * (1.0 / _TRBDF2_GAMMA + 1.0 / (1.0 - _TRBDF2_GAMMA))
_TRBDF2_E1 = 2.0 * _TRBDF2_ERROR_CONSTANT / (1.0 - _TRBDF2_GAMMA)
_NEWTON_MAX_ITERATIONS = 6
_JACOBIAN_KEEP_RATE = 0.05  # recompute J when a Newton iteration contracted slower
_JACOBIAN_MAX_AGE = 10  # and at least every 10 accepted steps
_NEWTON_KAPPA = 0.03  # converged when the estimated iteration error is below 0.03 tolerances

# ---------------------------------------------------------------------------------------
# Linear algebra
# ---------------------------------------------------------------------------------------


@numba.njit(cache=True)
def lu_factor(a, pivots, band):
    """Factor ``a`` in place into P L U with partial pivoting (LINPACK ``dgefa`` order).

    Only the band of ``a`` is touched: the lower and upper bandwidths are measured from
    the nonzero entries first and stored in ``band[0]`` and ``band[1]`` for
    :func:`lu_solve`; a dense matrix simply has bandwidths ``n - 1``.

    Parameters
    ----------
    a : float64[:, ::1]
        Square matrix, overwritten by the multipliers of L (below the diagonal) and U.
    pivots : int64[::1]
        Output: the row swapped with row ``k`` at step ``k``.
    band : int64[::1]
        Output: lower bandwidth, upper bandwidth.

    Returns
    -------
    int
        0 on success, 1 if a zero pivot was met (singular matrix).
    """
    n = a.shape[0]
    lower = 0
    upper = 0
    for i in range(n):
        for j in range(n):
            if a[i, j] != 0.0:
                if i - j > lower:
                    lower = i - j
                elif j - i > upper:
                    upper = j - i
    band[0] = lower
    band[1] = upper
    for k in range(n - 1):
        last_row = min(n - 1, k + lower)
        last_column = min(n - 1, k + lower + upper)
        pivot_row = k
        largest = abs(a[k, k])
        for i in range(k + 1, last_row + 1):
            if abs(a[i, k]) > largest:
                largest = abs(a[i, k])
                pivot_row = i
        pivots[k] = pivot_row
        if largest == 0.0:
            return 1
        if pivot_row != k:
            for j in range(k, last_column + 1):
                swap = a[k, j]
                a[k, j] = a[pivot_row, j]
                a[pivot_row, j] = swap
        inverse_pivot = 1.0 / a[k, k]
        for i in range(k + 1, last_row + 1):
            multiplier = a[i, k] * inverse_pivot
            a[i, k] = multiplier
            if multiplier != 0.0:
                for j in range(k + 1, last_column + 1):
                    a[i, j] -= multiplier * a[k, j]
    pivots[n - 1] = n - 1
    if a[n - 1, n - 1] == 0.0 or not math.isfinite(a[n - 1, n - 1]):
        return 1
    return 0


@numba.njit(cache=True)
def lu_solve(a, pivots, band, b):
    """Solve ``A y = b`` in place with the factors from :func:`lu_factor`.

    Parameters
    ----------
    a : float64[:, ::1]
        The factors.
    pivots, band : int64[::1]
        As returned by :func:`lu_factor`.
    b : float64[::1]
        Right-hand side, overwritten by the solution.
    """
    n = a.shape[0]
    lower = band[0]
    upper = band[1]
    for k in range(n - 1):
        pivot_row = pivots[k]
        if pivot_row != k:
            swap = b[k]
            b[k] = b[pivot_row]
            b[pivot_row] = swap
        bk = b[k]
        if bk != 0.0:
            for i in range(k + 1, min(n - 1, k + lower) + 1):
                b[i] -= a[i, k] * bk
    width = lower + upper
    for i in range(n - 1, -1, -1):
        total = b[i]
        for j in range(i + 1, min(n - 1, i + width) + 1):
            total -= a[i, j] * b[j]
        b[i] = total / a[i, i]


# ---------------------------------------------------------------------------------------
# Small helpers
# ---------------------------------------------------------------------------------------


@numba.njit(cache=True)
def _finish(stats, status, t, h, worst):
    stats[_STATUS] = status
    stats[_TIME] = t
    stats[_STEP] = h
    if worst >= 0:
        stats[_WORST] = worst
    return status


@numba.njit(cache=True)
def _first_non_finite(vector):
    for i in range(vector.shape[0]):
        if not math.isfinite(vector[i]):
            return i
    return -1


@numba.njit(cache=True)
def _error_norm(error, x, x_new, atol, rtol):
    """RMS of error_i / (atol_i + rtol max(|x_i|, |x_new_i|)) and the index of the worst.

    The worst is the first NaN entry if there is one, else the largest.
    """
    n = error.shape[0]
    total = 0.0
    worst = 0
    worst_value = -1.0
    found_nan = False
    for i in range(n):
        scale = atol[i] + rtol * max(abs(x[i]), abs(x_new[i]))
        ratio = abs(error[i]) / scale
        if math.isnan(ratio):
            if not found_nan:
                found_nan = True
                worst = i
        elif not found_nan and ratio > worst_value:
            worst_value = ratio
            worst = i
        total += ratio * ratio
    return math.sqrt(total / n), worst


@numba.njit(cache=True)
def _step_size_floor(t, t_end):
    return 16.0 * _EPS * max(abs(t), abs(t_end))


@numba.njit(cache=True)
def _initial_step(rhs, mode, t, x, f0, p, tab, work, rtol, atol, order, h_max, span, x1, f1, stats):
    """Hairer's starting step (Hairer, Norsett & Wanner, Solving ODEs I, section II.4)."""
    n = x.shape[0]
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        scale = atol[i] + rtol * abs(x[i])
        d0 += (x[i] / scale) ** 2
        d1 += (f0[i] / scale) ** 2
    d0 = math.sqrt(d0 / n)
    d1 = math.sqrt(d1 / n)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, span)
    if h_max > 0.0:
        h0 = min(h0, h_max)
    for i in range(n):
        x1[i] = x[i] + h0 * f0[i]
    status = rhs(mode, t + h0, x1, p, tab, work, f1)
    stats[_RHS_CALLS] += 1
    if status != 0:
        return h0 * 0.01
    d2 = 0.0
    for i in range(n):
        scale = atol[i] + rtol * abs(x[i])
        d2 += ((f1[i] - f0[i]) / scale) ** 2
    d2 = math.sqrt(d2 / n) / h0
    if not math.isfinite(d2):
        return h0 * 0.01
    largest = max(d1, d2)
    h1 = max(1e-6, h0 * 1e-3) if largest <= 1e-15 else (0.01 / largest) ** (1.0 / (order + 1.0))
    h = min(100.0 * h0, h1, span)
    if h_max > 0.0:
        h = min(h, h_max)
    return h


@numba.njit(cache=True)
def _write_samples(
    observe,
    mode,
    t_old,
    h,
    t_new,
    x_old,
    x_new,
    dense,
    values_new,
    t_eval,
    next_sample,
    p,
    tab,
    work,
    output_index,
    out,
    x_sample,
    values_sample,
    stats,
):
    """Write the output samples in (t_old, t_new] by dense output.

    The interpolant is ``(1 - s) x_old + s (x_new + (1 - s) (K1 + s (K2 + s K3)))`` with
    ``s = (t - t_old) / h`` and K1..K3 = ``dense[0:3]``.

    Returns the index of the next unwritten sample, also in ``stats[11]``, or -1 if
    ``observe`` failed at sample ``stats[11]``.
    """
    n = x_old.shape[0]
    n_samples = t_eval.shape[0]
    n_outputs = output_index.shape[0]
    k = next_sample
    while k < n_samples and t_eval[k] <= t_new:
        if t_eval[k] == t_new:
            for j in range(n_outputs):
                out[k, j] = values_new[output_index[j]]
        else:
            theta = (t_eval[k] - t_old) / h
            one_minus = 1.0 - theta
            for i in range(n):
                x_sample[i] = one_minus * x_old[i] + theta * (
                    x_new[i]
                    + one_minus * (dense[0, i] + theta * (dense[1, i] + theta * dense[2, i]))
                )
            status = observe(mode, t_eval[k], x_sample, p, tab, work, values_sample)
            if status != 0:
                stats[_SAMPLES] = k
                return -1
            for j in range(n_outputs):
                out[k, j] = values_sample[output_index[j]]
        k += 1
    stats[_SAMPLES] = k
    return k


@numba.njit(cache=True)
def _controller_factor(err, exponent):
    """h_new = h / factor from the error of an accepted or rejected step."""
    if err <= 0.0:
        return _FAC_MAX_GROW
    return max(_FAC_MAX_GROW, min(_FAC_MAX_SHRINK, err**exponent / _SAFETY))


@numba.njit(cache=True)
def _limit_step(h, h_max, t, t_end):
    """The step to try from ``t``: at most ``h_max`` (if > 0), and ending exactly at
    ``t_end`` when it would reach it within 0.01 %. Returns ``(h, last_step)``."""
    if h_max > 0.0 and h > h_max:
        h = h_max
    remaining = t_end - t
    if h * 1.0001 >= remaining:
        return remaining, True
    return h, False


@numba.njit(cache=True)
def _error_test(error, x, x_new, atol, rtol, stats):
    """The step's error norm (:func:`_error_norm`), non-finite if ``x_new`` is.

    ``stats[3]`` gets the worst state: the first non-finite one of ``x_new``, if any.
    """
    err, worst = _error_norm(error, x, x_new, atol, rtol)
    if not math.isfinite(err):
        bad = _first_non_finite(x_new)
        if bad >= 0:
            worst = bad
    stats[_WORST] = worst
    return err


@numba.njit(cache=True)
def _evaluate_end(rhs, observe, mode, t_new, x_new, p, tab, work, f_new, values_new, stats):
    """``rhs`` and ``observe`` at a step's end, which passed the error test: the model
    must also evaluate there. Returns 0, :data:`NON_FINITE` (``stats[3]``: the first
    non-finite derivative) or :data:`MODEL_FAILURE`."""
    status = rhs(mode, t_new, x_new, p, tab, work, f_new)
    stats[_RHS_CALLS] += 1
    if status != 0:
        return MODEL_FAILURE
    bad = _first_non_finite(f_new)
    if bad >= 0:
        stats[_WORST] = bad
        return NON_FINITE
    if observe(mode, t_new, x_new, p, tab, work, values_new) != 0:
        return MODEL_FAILURE
    return 0


@numba.njit(cache=True)
def _switch_mode(select_mode, rhs, mode, t, x, f, p, tab, work, values, state_map, stats):
    """Apply ``select_mode``'s choice at an accepted point ``(t, x)`` with outputs ``values``.

    On a switch ``x`` takes the new mode's states from ``values`` (``state_map``) and ``f``
    its derivatives. Returns ``(mode, status)``: status 0, :data:`MODEL_FAILURE` (a mode
    outside ``state_map``, or ``rhs`` failed) or :data:`NON_FINITE` (``stats[3]``: the
    first non-finite state or derivative).
    """
    new_mode = select_mode(mode, t, x, p, tab, work, values)
    if new_mode == mode:
        return mode, 0
    if new_mode < 0 or new_mode >= state_map.shape[0]:
        return mode, MODEL_FAILURE
    for i in range(x.shape[0]):
        x[i] = values[state_map[new_mode, i]]
    stats[_SWITCHES] += 1
    stats[_MODE] = new_mode
    status = rhs(new_mode, t, x, p, tab, work, f)
    stats[_RHS_CALLS] += 1
    if status != 0:
        return new_mode, MODEL_FAILURE
    bad = _first_non_finite(x)
    if bad < 0:
        bad = _first_non_finite(f)
    if bad >= 0:
        stats[_WORST] = bad
        return new_mode, NON_FINITE
    return new_mode, 0


# ---------------------------------------------------------------------------------------
# Rosenbrock methods (Rodas4, Rodas5P)
# ---------------------------------------------------------------------------------------


@numba.njit(cache=True)
def _rosenbrock_tableau(method):
    """``(A, C, alpha, D, H, gamma, order)`` of Rodas5P or (any other method) Rodas4."""
    if method == METHOD_RODAS5P:
        return (_RODAS5P_A, _RODAS5P_C, _RODAS5P_ALPHA, _RODAS5P_D, _RODAS5P_H, _RODAS5P_GAMMA, 5.0)
    return (_RODAS4_A, _RODAS4_C, _RODAS4_ALPHA, _RODAS4_D, _RODAS4_H, _RODAS4_GAMMA, 4.0)


@numba.njit(cache=True)
def _run_rosenbrock(
    rhs,
    jac,
    observe,
    select_mode,
    tableau,
    t_eval,
    x,
    f0,
    mode,
    p,
    tab,
    work,
    rtol,
    atol,
    h_initial,
    h_max,
    max_steps,
    output_index,
    state_map,
    values_new,
    out,
    stats,
):
    coefficient_a, coefficient_c, alpha, coefficient_d, coefficient_h, gamma, order = tableau
    n = x.shape[0]
    stages = alpha.shape[0]
    n_samples = t_eval.shape[0]
    t = t_eval[0]
    t_end = t_eval[n_samples - 1]
    span = t_end - t
    stage_k = np.empty((stages, n))
    argument = np.empty(n)
    stage_f = np.empty(n)
    x_new = np.empty(n)
    f_new = np.empty(n)
    jacobian = np.empty((n, n))
    jacobian_new = np.empty((n, n))
    dfdt = np.empty(n)
    dfdt_new = np.empty(n)
    matrix = np.empty((n, n))
    pivots = np.empty(n, dtype=np.int64)
    band = np.zeros(2, dtype=np.int64)
    dense = np.zeros((3, n))
    x_sample = np.empty(n)
    values_sample = np.empty(values_new.shape[0])
    exponent = 1.0 / order

    status = jac(mode, t, x, p, tab, work, jacobian, dfdt)
    stats[_JAC_CALLS] += 1
    if status != 0:
        return _finish(stats, MODEL_FAILURE, t, 0.0, -1)
    # The model keeps its Newton guesses in `work`; a rejected trial point may leave them
    # far from the solution, so every retry starts again from the last accepted ones.
    work_accepted = work.copy()
    if h_initial > 0.0:
        h = min(h_initial, span)
    else:
        h = _initial_step(
            rhs, mode, t, x, f0, p, tab, work, rtol, atol, order, h_max, span, x_new, f_new, stats
        )
    next_sample = 1
    rejected_last = False
    first_accepted = True
    h_accepted = 0.0
    err_accepted = 0.0
    failure = STEP_TOO_SMALL
    while True:
        if stats[_ACCEPTED] + stats[_REJECTED] >= max_steps:
            return _finish(stats, MAX_STEPS, t, h, -1)
        h, last_step = _limit_step(h, h_max, t, t_end)
        if not last_step and h < _step_size_floor(t, t_end):
            return _finish(stats, failure, t, h, -1)
        if rejected_last:
            work[:] = work_accepted
        inverse_gamma_h = 1.0 / (gamma * h)
        for i in range(n):
            for j in range(n):
                matrix[i, j] = -jacobian[i, j]
            matrix[i, i] += inverse_gamma_h
        singular = lu_factor(matrix, pivots, band)
        stats[_LU_COUNT] += 1
        if singular != 0:
            stats[_REJECTED] += 1
            failure = STEP_TOO_SMALL
            rejected_last = True
            h *= _FAILURE_SHRINK
            continue
        model_failed = False
        for stage in range(stages):
            if stage == 0:
                for m in range(n):
                    stage_f[m] = f0[m]
            else:
                for m in range(n):
                    argument[m] = x[m]
                for j in range(stage):
                    a_ij = coefficient_a[stage, j]
                    if a_ij != 0.0:
                        for m in range(n):
                            argument[m] += a_ij * stage_k[j, m]
                status = rhs(mode, t + alpha[stage] * h, argument, p, tab, work, stage_f)
                stats[_RHS_CALLS] += 1
                if status != 0:
                    model_failed = True
                    break
            hd = h * coefficient_d[stage]
            for m in range(n):
                stage_k[stage, m] = stage_f[m] + hd * dfdt[m]
            for j in range(stage):
                c_ij = coefficient_c[stage, j] / h
                if c_ij != 0.0:
                    for m in range(n):
                        stage_k[stage, m] += c_ij * stage_k[j, m]
            lu_solve(matrix, pivots, band, stage_k[stage])
        if model_failed:
            stats[_REJECTED] += 1
            failure = MODEL_FAILURE
            rejected_last = True
            h *= _FAILURE_SHRINK
            continue
        last = stages - 1
        for m in range(n):
            x_new[m] = argument[m] + stage_k[last, m]
        err = _error_test(stage_k[last], x, x_new, atol, rtol, stats)
        if not math.isfinite(err):
            stats[_REJECTED] += 1
            failure = NON_FINITE
            rejected_last = True
            h *= _FAILURE_SHRINK
            continue
        if err > 1.0:
            stats[_REJECTED] += 1
            failure = STEP_TOO_SMALL
            rejected_last = True
            h = h / _controller_factor(err, exponent)
            continue
        t_new = t_end if last_step else t + h
        status = _evaluate_end(
            rhs, observe, mode, t_new, x_new, p, tab, work, f_new, values_new, stats
        )
        if status == 0:
            stats[_JAC_CALLS] += 1
            if jac(mode, t_new, x_new, p, tab, work, jacobian_new, dfdt_new) != 0:
                status = MODEL_FAILURE
        if status != 0:
            stats[_REJECTED] += 1
            failure = status
            rejected_last = True
            h *= _FAILURE_SHRINK
            continue
        # Accept.
        stats[_ACCEPTED] += 1
        for row in range(3):
            for m in range(n):
                dense[row, m] = 0.0
            for j in range(stages):
                h_mj = coefficient_h[row, j]
                if h_mj != 0.0:
                    for m in range(n):
                        dense[row, m] += h_mj * stage_k[j, m]
        next_sample = _write_samples(
            observe,
            mode,
            t,
            h,
            t_new,
            x,
            x_new,
            dense,
            values_new,
            t_eval,
            next_sample,
            p,
            tab,
            work,
            output_index,
            out,
            x_sample,
            values_sample,
            stats,
        )
        if next_sample < 0:
            return _finish(stats, MODEL_FAILURE, t_eval[int(stats[_SAMPLES])], h, -1)
        factor = _controller_factor(err, exponent)
        if not first_accepted:
            # Gustafsson's predictive controller, as in rodas.f.
            predicted = (h_accepted / h) * (err * err / err_accepted) ** exponent / _SAFETY
            predicted = max(_FAC_MAX_GROW, min(_FAC_MAX_SHRINK, predicted))
            factor = max(factor, predicted)
        first_accepted = False
        h_accepted = h
        err_accepted = max(1e-2, err)
        h_next = h / factor
        if rejected_last:
            h_next = min(h_next, h)
        rejected_last = False
        failure = STEP_TOO_SMALL
        t = t_new
        for m in range(n):
            x[m] = x_new[m]
            f0[m] = f_new[m]
        jacobian, jacobian_new = jacobian_new, jacobian
        dfdt, dfdt_new = dfdt_new, dfdt
        stats[_TIME] = t
        stats[_STEP] = h
        new_mode, status = _switch_mode(
            select_mode, rhs, mode, t, x, f0, p, tab, work, values_new, state_map, stats
        )
        if status != 0:
            return _finish(stats, status, t, h, -1)
        if new_mode != mode:
            mode = new_mode
            stats[_JAC_CALLS] += 1
            if jac(mode, t, x, p, tab, work, jacobian, dfdt) != 0:
                return _finish(stats, MODEL_FAILURE, t, h, -1)
            first_accepted = True
        work_accepted[:] = work
        if last_step:
            return _finish(stats, SUCCESS, t, h, -1)
        h = h_next


# ---------------------------------------------------------------------------------------
# TR-BDF2
# ---------------------------------------------------------------------------------------


@numba.njit(cache=True)
def _newton(
    rhs,
    mode,
    t_stage,
    z,
    base,
    dh,
    matrix,
    pivots,
    band,
    p,
    tab,
    work,
    f,
    delta,
    atol,
    rtol,
    newton_state,
    stats,
):
    """Simplified Newton iteration for z - dh f(t_stage, z) = base.

    Returns (status, iterations): status 0 converged, 1 diverged or too slow,
    ``MODEL_FAILURE`` or ``NON_FINITE``. ``newton_state[0]`` carries the convergence
    estimate eta between calls (Hairer & Wanner, section IV.8); ``newton_state[1]``
    returns the largest contraction rate theta seen in this call (0 after one iteration).
    """
    n = z.shape[0]
    eta = max(newton_state[0], _EPS) ** 0.8
    newton_state[1] = 0.0
    previous_norm = 0.0
    for iteration in range(_NEWTON_MAX_ITERATIONS):
        status = rhs(mode, t_stage, z, p, tab, work, f)
        stats[_RHS_CALLS] += 1
        if status != 0:
            return MODEL_FAILURE, iteration + 1
        for i in range(n):
            delta[i] = base[i] + dh * f[i] - z[i]
        lu_solve(matrix, pivots, band, delta)
        total = 0.0
        for i in range(n):
            z[i] += delta[i]
            scale = atol[i] + rtol * abs(z[i])
            total += (delta[i] / scale) ** 2
        norm = math.sqrt(total / n)
        if not math.isfinite(norm):
            return NON_FINITE, iteration + 1
        if iteration > 0:
            theta = norm / previous_norm
            newton_state[1] = max(newton_state[1], theta)
            if theta >= 0.9:
                return 1, iteration + 1
            eta = theta / (1.0 - theta)
        if eta * norm <= _NEWTON_KAPPA or norm <= 1e-12:
            newton_state[0] = eta
            return 0, iteration + 1
        previous_norm = norm
    return 1, _NEWTON_MAX_ITERATIONS


@numba.njit(cache=True)
def _run_trbdf2(
    rhs,
    jac,
    observe,
    select_mode,
    t_eval,
    x,
    f0,
    mode,
    p,
    tab,
    work,
    rtol,
    atol,
    h_initial,
    h_max,
    max_steps,
    output_index,
    state_map,
    values_new,
    out,
    stats,
):
    n = x.shape[0]
    n_samples = t_eval.shape[0]
    t = t_eval[0]
    t_end = t_eval[n_samples - 1]
    span = t_end - t
    gamma = _TRBDF2_GAMMA
    d = _TRBDF2_D
    w = _TRBDF2_W
    z = np.empty(n)
    f_stage = np.empty(n)
    f_gamma = np.empty(n)
    f_end = np.empty(n)
    base = np.empty(n)
    delta = np.empty(n)
    x_new = np.empty(n)
    f_new = np.empty(n)
    estimate = np.empty(n)
    jacobian = np.empty((n, n))
    dfdt = np.empty(n)
    matrix = np.empty((n, n))
    pivots = np.empty(n, dtype=np.int64)
    band = np.zeros(2, dtype=np.int64)
    dense = np.zeros((3, n))
    x_sample = np.empty(n)
    values_sample = np.empty(values_new.shape[0])
    newton_state = np.zeros(2)
    exponent = 1.0 / 3.0
    slope_start = f0.copy()  # slope of the dense output at the start of the step

    status = jac(mode, t, x, p, tab, work, jacobian, dfdt)
    stats[_JAC_CALLS] += 1
    if status != 0:
        return _finish(stats, MODEL_FAILURE, t, 0.0, -1)
    # The model keeps its Newton guesses in `work`; a rejected trial point may leave them
    # far from the solution, so every retry starts again from the last accepted ones.
    work_accepted = work.copy()
    jacobian_fresh = True  # evaluated at the current (t, x)
    jacobian_reusable = True
    jacobian_age = 0  # accepted steps since the Jacobian was evaluated
    theta_step = 0.0
    factored_h = -1.0
    if h_initial > 0.0:
        h = min(h_initial, span)
    else:
        h = _initial_step(
            rhs, mode, t, x, f0, p, tab, work, rtol, atol, 2.0, h_max, span, x_new, f_new, stats
        )
    next_sample = 1
    rejected_last = False
    failure = STEP_TOO_SMALL
    while True:
        if stats[_ACCEPTED] + stats[_REJECTED] >= max_steps:
            return _finish(stats, MAX_STEPS, t, h, -1)
        h, last_step = _limit_step(h, h_max, t, t_end)
        if not last_step and h < _step_size_floor(t, t_end):
            return _finish(stats, failure, t, h, -1)
        if rejected_last:
            work[:] = work_accepted
        if not jacobian_reusable and not jacobian_fresh:
            status = jac(mode, t, x, p, tab, work, jacobian, dfdt)
            stats[_JAC_CALLS] += 1
            if status != 0:
                return _finish(stats, MODEL_FAILURE, t, h, -1)
            jacobian_fresh = True
            jacobian_reusable = True
            jacobian_age = 0
            factored_h = -1.0
        dh = d * h
        if h != factored_h:
            for i in range(n):
                for j in range(n):
                    matrix[i, j] = -dh * jacobian[i, j]
                matrix[i, i] += 1.0
            singular = lu_factor(matrix, pivots, band)
            stats[_LU_COUNT] += 1
            factored_h = h
            if singular != 0:
                stats[_REJECTED] += 1
                failure = STEP_TOO_SMALL
                rejected_last = True
                h *= _FAILURE_SHRINK
                continue
        # Trapezoidal stage to t + gamma h.
        for i in range(n):
            base[i] = x[i] + dh * f0[i]
            z[i] = x[i]  # not x + gamma h f0: explicit predictors overshoot stiff components
        newton_status, iterations = _newton(
            rhs,
            mode,
            t + gamma * h,
            z,
            base,
            dh,
            matrix,
            pivots,
            band,
            p,
            tab,
            work,
            f_stage,
            delta,
            atol,
            rtol,
            newton_state,
            stats,
        )
        theta_step = newton_state[1]
        if newton_status == 0:
            for i in range(n):
                f_gamma[i] = (z[i] - x[i]) / dh - f0[i]
            # BDF2 stage to t + h; predictor: the line through x and z.
            for i in range(n):
                base[i] = (1.0 - w) * x[i] + w * z[i]
                x_new[i] = x[i] + (z[i] - x[i]) / gamma
            newton_status, iterations = _newton(
                rhs,
                mode,
                t + h,
                x_new,
                base,
                dh,
                matrix,
                pivots,
                band,
                p,
                tab,
                work,
                f_stage,
                delta,
                atol,
                rtol,
                newton_state,
                stats,
            )
        if newton_status != 0:
            stats[_REJECTED] += 1
            rejected_last = True
            if newton_status >= MODEL_FAILURE:  # MODEL_FAILURE or NON_FINITE
                failure = newton_status
                h *= _FAILURE_SHRINK
                if newton_status == NON_FINITE:
                    bad = _first_non_finite(z)
                    stats[_WORST] = bad if bad >= 0 else _first_non_finite(x_new)
            elif not jacobian_fresh:
                jacobian_reusable = False  # retry with a fresh Jacobian and the same h
                failure = STEP_TOO_SMALL
            else:
                failure = STEP_TOO_SMALL
                h *= _FAILURE_SHRINK
            newton_state[0] = 0.0
            continue
        for i in range(n):
            f_end[i] = (x_new[i] - base[i]) / dh
            estimate[i] = h * (_TRBDF2_E0 * f0[i] + _TRBDF2_EG * f_gamma[i] + _TRBDF2_E1 * f_end[i])
        lu_solve(matrix, pivots, band, estimate)
        err = _error_test(estimate, x, x_new, atol, rtol, stats)
        if not math.isfinite(err):
            stats[_REJECTED] += 1
            failure = NON_FINITE
            rejected_last = True
            h *= _FAILURE_SHRINK
            continue
        if err > 1.0:
            stats[_REJECTED] += 1
            failure = STEP_TOO_SMALL
            rejected_last = True
            h = h / _controller_factor(err, exponent)
            if not jacobian_fresh:
                jacobian_reusable = False  # the filter of the estimate needs a current J
            continue
        theta_step = max(theta_step, newton_state[1])
        t_new = t_end if last_step else t + h
        status = _evaluate_end(
            rhs, observe, mode, t_new, x_new, p, tab, work, f_new, values_new, stats
        )
        if status != 0:
            stats[_REJECTED] += 1
            failure = status
            rejected_last = True
            h *= _FAILURE_SHRINK
            continue
        # Accept. Dense output: cubic Hermite through x and x_new with the slopes that the
        # BDF2 formula implies at both ends (f_end of this and of the previous step), not
        # f evaluated there: on stiff components f(x) amplifies the error of x by h |lambda|.
        stats[_ACCEPTED] += 1
        for i in range(n):
            difference = x_new[i] - x[i]
            dense[0, i] = h * slope_start[i] - difference
            dense[1, i] = 2.0 * difference - h * (slope_start[i] + f_end[i])
            dense[2, i] = 0.0
            slope_start[i] = f_end[i]
        next_sample = _write_samples(
            observe,
            mode,
            t,
            h,
            t_new,
            x,
            x_new,
            dense,
            values_new,
            t_eval,
            next_sample,
            p,
            tab,
            work,
            output_index,
            out,
            x_sample,
            values_sample,
            stats,
        )
        if next_sample < 0:
            return _finish(stats, MODEL_FAILURE, t_eval[int(stats[_SAMPLES])], h, -1)
        h_next = h / _controller_factor(err, exponent)
        if rejected_last:
            h_next = min(h_next, h)
        rejected_last = False
        failure = STEP_TOO_SMALL
        t = t_new
        for i in range(n):
            x[i] = x_new[i]
            f0[i] = f_new[i]
        jacobian_fresh = False
        jacobian_age += 1
        # Keep the Jacobian while the Newton iterations contract fast, for a few steps at
        # most: a stale J also distorts the filtered error estimate (after the fast jump
        # of van der Pol's oscillator, an old J with a positive eigenvalue inflated it).
        jacobian_reusable = theta_step <= _JACOBIAN_KEEP_RATE and jacobian_age < _JACOBIAN_MAX_AGE
        stats[_TIME] = t
        stats[_STEP] = h
        new_mode, status = _switch_mode(
            select_mode, rhs, mode, t, x, f0, p, tab, work, values_new, state_map, stats
        )
        if status != 0:
            return _finish(stats, status, t, h, -1)
        if new_mode != mode:
            mode = new_mode
            for i in range(n):
                slope_start[i] = f0[i]
            jacobian_reusable = False
        work_accepted[:] = work
        if last_step:
            return _finish(stats, SUCCESS, t, h, -1)
        h = h_next


# ---------------------------------------------------------------------------------------
# Entry point
# ---------------------------------------------------------------------------------------


def integrate_impl(
    rhs,
    jac,
    observe,
    select_mode,
    method,
    t_eval,
    x0,
    mode0,
    p,
    tab,
    work,
    rtol,
    atol,
    h_initial,
    h_max,
    max_steps,
    output_index,
    state_map,
    n_values,
    out,
    stats,
):
    """Integrate a model over ``t_eval`` inside compiled code.

    Parameters
    ----------
    rhs, jac, observe, select_mode : numba first-class functions
        The model, compiled with the signatures of :mod:`acausal.compile.signatures`.
    method : int
        :data:`METHOD_RODAS4`, :data:`METHOD_TRBDF2` or :data:`METHOD_RODAS5P`.
    t_eval : float64[::1]
        Strictly increasing output times in s; ``t_eval[0]`` is the start time and
        ``t_eval[-1]`` the end time.
    x0 : float64[::1]
        Initial state (in the coordinates of ``mode0``).
    mode0 : int
        Initial mode.
    p, tab, work : float64[::1]
        Parameters, packed tables, model scratch (passed through to the model).
    rtol : float
        Relative tolerance.
    atol : float64[::1]
        Absolute tolerance per state, in each state's unit.
    h_initial : float
        First step size in s; 0 chooses it automatically.
    h_max : float
        Largest step size in s; 0 means no limit.
    max_steps : int
        Largest number of accepted plus rejected steps.
    output_index : int64[::1]
        ``out[k, j] = values[output_index[j]]`` with ``values`` from ``observe``.
    state_map : int64[:, ::1]
        Shape (modes, n): after a switch to mode ``m``, ``x[i] = values[state_map[m, i]]``.
    n_values : int
        Length of the ``values`` vector that ``observe`` fills.
    out : float64[:, ::1]
        Output, shape (len(t_eval), len(output_index)).
    stats : float64[::1]
        Output, length >= 12, see :data:`STATS_FIELDS`.

    Returns
    -------
    int
        The status code, also in ``stats[0]``.

    Notes
    -----
    This is the pure-Python body; :func:`integrate` is its numba compilation with
    :data:`INTEGRATE_SIGNATURE`. It stays uncompiled so that a benchmark can compile the
    same loop with the model functions bound statically (``numba.njit(integrate_impl)``).
    """
    if stats.shape[0] < STATS_LENGTH:
        return INVALID_ARGUMENT
    for i in range(stats.shape[0]):
        stats[i] = 0.0
    n = x0.shape[0]
    n_samples = t_eval.shape[0]
    stats[_WORST] = -1.0
    stats[_MODE] = mode0
    stats[_TIME] = t_eval[0] if n_samples > 0 else 0.0
    if (
        n == 0
        or n_samples == 0
        or atol.shape[0] != n
        or out.shape[0] != n_samples
        or out.shape[1] != output_index.shape[0]
        or n_values < 1
        or state_map.shape[1] != n
        or method < METHOD_RODAS4
        or method > METHOD_RODAS5P
    ):
        stats[_STATUS] = INVALID_ARGUMENT
        return INVALID_ARGUMENT
    for j in range(output_index.shape[0]):
        if output_index[j] < 0 or output_index[j] >= n_values:
            stats[_STATUS] = INVALID_ARGUMENT
            return INVALID_ARGUMENT
    for k in range(1, n_samples):
        if not t_eval[k] > t_eval[k - 1]:
            stats[_STATUS] = INVALID_ARGUMENT
            return INVALID_ARGUMENT
    t = t_eval[0]
    mode = mode0
    x = x0.copy()
    f0 = np.empty(n)
    values = np.empty(n_values)
    bad = _first_non_finite(x)
    if bad >= 0:
        return _finish(stats, NON_FINITE, t, 0.0, bad)
    status = rhs(mode, t, x, p, tab, work, f0)
    stats[_RHS_CALLS] += 1
    if status != 0:
        return _finish(stats, MODEL_FAILURE, t, 0.0, -1)
    bad = _first_non_finite(f0)
    if bad >= 0:
        return _finish(stats, NON_FINITE, t, 0.0, bad)
    status = observe(mode, t, x, p, tab, work, values)
    if status != 0:
        return _finish(stats, MODEL_FAILURE, t, 0.0, -1)
    for j in range(output_index.shape[0]):
        out[0, j] = values[output_index[j]]
    stats[_SAMPLES] = 1
    mode, status = _switch_mode(
        select_mode, rhs, mode, t, x, f0, p, tab, work, values, state_map, stats
    )
    if status != 0:
        return _finish(stats, status, t, 0.0, -1)
    if n_samples == 1:
        return _finish(stats, SUCCESS, t, 0.0, -1)
    if method == METHOD_TRBDF2:
        return _run_trbdf2(
            rhs,
            jac,
            observe,
            select_mode,
            t_eval,
            x,
            f0,
            mode,
            p,
            tab,
            work,
            rtol,
            atol,
            h_initial,
            h_max,
            max_steps,
            output_index,
            state_map,
            values,
            out,
            stats,
        )
    return _run_rosenbrock(
        rhs,
        jac,
        observe,
        select_mode,
        _rosenbrock_tableau(method),
        t_eval,
        x,
        f0,
        mode,
        p,
        tab,
        work,
        rtol,
        atol,
        h_initial,
        h_max,
        max_steps,
        output_index,
        state_map,
        values,
        out,
        stats,
    )


#: Explicit numba signature of :func:`integrate`.
INTEGRATE_SIGNATURE = types.int64(
    RHS_FUNCTION_TYPE,
    JAC_FUNCTION_TYPE,
    OBSERVE_FUNCTION_TYPE,
    SELECT_FUNCTION_TYPE,
    types.int64,  # method
    types.float64[::1],  # t_eval
    types.float64[::1],  # x0
    types.int64,  # mode0
    types.float64[::1],  # p
    types.float64[::1],  # tab
    types.float64[::1],  # work
    types.float64,  # rtol
    types.float64[::1],  # atol
    types.float64,  # h_initial
    types.float64,  # h_max
    types.int64,  # max_steps
    types.int64[::1],  # output_index
    types.int64[:, ::1],  # state_map
    types.int64,  # n_values
    types.float64[:, ::1],  # out
    types.float64[::1],  # stats
)

integrate = numba.njit(INTEGRATE_SIGNATURE, cache=True)(integrate_impl)


@numba.njit(SELECT_SIGNATURE, cache=True)
def keep_mode(mode, t, x, p, tab, work, values):
    """A ``select_mode`` for models with a single state set: always keep ``mode``."""
    return mode


def _vector(values, dtype=np.float64):
    """``values`` as a writeable C-contiguous array (no copy when it already is one)."""
    if values is None:
        return np.zeros(0, dtype=dtype)
    array = np.ascontiguousarray(values, dtype=dtype)
    if not array.flags.writeable:
        array = array.copy()
    return array


def run_integrator(
    functions,
    method,
    t_eval,
    x0,
    mode0=0,
    p=None,
    tab=None,
    work=None,
    rtol=1e-6,
    atol=1e-9,
    h_initial=0.0,
    h_max=0.0,
    max_steps=1_000_000,
    output_index=None,
    state_map=None,
    n_values=None,
):
    """Allocate the outputs, call :func:`integrate` and return ``(out, stats)``.

    Parameters
    ----------
    functions : sequence or object
        ``(rhs, jac, observe, select_mode)``, or an object (a generated module) with
        these attributes; ``select_mode`` may be missing or None (then :func:`keep_mode`).
    method : int or None
        Method number; None means :data:`DEFAULT_METHOD`.
    t_eval : array_like
        Output times in s, strictly increasing.
    x0 : array_like
        Initial state.
    mode0 : int
        Initial mode.
    p, tab, work : array_like, optional
        Parameters, packed tables, model scratch; empty when None. ``work`` is used in
        place when it is already a contiguous float64 array.
    rtol : float
        Relative tolerance.
    atol : float or array_like
        Absolute tolerance, one for all states or one per state.
    h_initial, h_max : float
        First and largest step size in s (0: automatic, no limit).
    max_steps : int
        Largest number of accepted plus rejected steps.
    output_index : array_like of int, optional
        Which entries of ``observe``'s values to store; all when None.
    state_map : array_like of int, optional
        Shape (modes, n); the identity for a single mode when None.
    n_values : int, optional
        Length of the values vector; ``len(x0)`` when None.

    Returns
    -------
    out : numpy.ndarray
        Shape (len(t_eval), len(output_index)).
    stats : numpy.ndarray
        Length :data:`STATS_LENGTH`, see :data:`STATS_FIELDS`; ``stats[0]`` is the status.
    """
    if isinstance(functions, Sequence):
        rhs, jac, observe = functions[0], functions[1], functions[2]
        select_mode = functions[3] if len(functions) > 3 else None
    else:
        rhs, jac, observe = functions.rhs, functions.jac, functions.observe
        select_mode = getattr(functions, "select_mode", None)
    if select_mode is None:
        select_mode = keep_mode
    if method is None:
        method = DEFAULT_METHOD
    t_eval = _vector(t_eval)
    x0 = _vector(x0)
    n = x0.shape[0]
    p = _vector(p)
    tab = _vector(tab)
    work = _vector(work)
    atol = _vector(np.broadcast_to(np.asarray(atol, dtype=np.float64), (n,)))
    if n_values is None:
        n_values = n
    if output_index is None:
        output_index = np.arange(n_values, dtype=np.int64)
    output_index = _vector(output_index, np.int64)
    if state_map is None:
        state_map = np.arange(n, dtype=np.int64)[None, :]
    state_map = _vector(np.atleast_2d(state_map), np.int64)
    out = np.full((t_eval.shape[0], output_index.shape[0]), np.nan)
    stats = np.zeros(STATS_LENGTH)
    integrate(
        rhs,
        jac,
        observe,
        select_mode,
        int(method),
        t_eval,
        x0,
        int(mode0),
        p,
        tab,
        work,
        float(rtol),
        atol,
        float(h_initial),
        float(h_max),
        int(max_steps),
        output_index,
        state_map,
        int(n_values),
        out,
        stats,
    )
    return out, stats


def describe_stats(stats):
    """The ``stats`` array as a dict keyed by :data:`STATS_FIELDS` (integers where whole)."""
    result = {}
    for name, value in zip(STATS_FIELDS, stats[:STATS_LENGTH], strict=True):
        if name in ("time_reached", "last_step_size"):
            result[name] = float(value)
        else:
            result[name] = int(value)
    return result


__all__ = [
    "DEFAULT_METHOD",
    "INTEGRATE_SIGNATURE",
    "INVALID_ARGUMENT",
    "MAX_STEPS",
    "METHOD_NAMES",
    "METHOD_RODAS4",
    "METHOD_RODAS5P",
    "METHOD_TRBDF2",
    "MODEL_FAILURE",
    "NON_FINITE",
    "STATS_FIELDS",
    "STATS_LENGTH",
    "STATUS_NAMES",
    "STEP_TOO_SMALL",
    "SUCCESS",
    "describe_stats",
    "integrate",
    "integrate_impl",
    "keep_mode",
    "lu_factor",
    "lu_solve",
    "run_integrator",
]
