"""The decision after the front: weighted Minkowski ranking, as the founding paper does.

A front is an ``n × m`` matrix ``F`` of objective values (one row per design,
one column per objective, all minimised) with the column names. Design ``i``
is ranked by its distance to a reference point ``F0``::

    D_i = (Σ_j w_j·|F_ij − F0_j|^p)^(1/p)

the weight INSIDE the power sum, as the paper writes it (Zeleny's compromise
programming). A weight ``w`` therefore scales its objective's distance by
``w^(1/p)``: the paper's w_DF = 1000 with p = 3 is a factor of 10 on eps_DF, not
1000. The defaults are the paper's: p = 3, w = 1000, 1, 1 on eps_DF, eps_PSD,
eps_S (an objective without a weight gets 1).

``F0`` is the front's ideal point (the component-wise minimum) by default,
``"zero"`` for the paper's literal utopia, or a vector of values (a validated
design's objectives). With ``normalise=True`` each objective is first mapped to
the front's ideal–nadir range, ideal → 0, nadir → 1, and ``F0`` with it.

Everything returned is plain numpy arrays and dicts, ranks 1-based, ready for a
CSV writer.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting
from scipy.stats import kendalltau, rankdata

from acausal.errors import InputDataError, UnknownNameError, did_you_mean

__all__ = [
    "DEFAULT_EXPONENT",
    "DEFAULT_WEIGHTS",
    "column_weights",
    "minkowski_distance",
    "non_dominated",
    "normalise",
    "rank_front",
    "reference_point",
    "stability_report",
]

DEFAULT_EXPONENT = 3.0
DEFAULT_WEIGHTS = {"eps_DF": 1000.0, "eps_PSD": 1.0, "eps_S": 1.0}


def non_dominated(objectives) -> np.ndarray:
    """Indices (ascending) of the non-dominated rows of an ``n × m`` objective matrix.

    Rows equal to each other are all kept. Uses pymoo's non-dominated sorting.
    """
    matrix = _matrix(objectives)
    return np.sort(NonDominatedSorting().do(matrix, only_non_dominated_front=True))


def reference_point(objectives, reference: str | Sequence[float] = "ideal") -> np.ndarray:
    """``F0``: the front's ideal point, the zero utopia, or the vector given.

    Parameters
    ----------
    objectives:
        The front, ``n × m``.
    reference:
        ``"ideal"`` (the component-wise minimum of the front), ``"zero"`` (the
        paper's utopia) or ``m`` values in the objectives' units.

    Raises
    ------
    InputDataError
        For an unknown word, or a vector of the wrong length or not finite.
    """
    matrix = _matrix(objectives)
    if isinstance(reference, str):
        if reference == "ideal":
            return matrix.min(axis=0)
        if reference == "zero":
            return np.zeros(matrix.shape[1])
        raise InputDataError(
            f"unknown reference '{reference}'",
            hint="give 'ideal', 'zero' or one value per objective (a validated design's)",
        )
    point = np.asarray(reference, dtype=float)
    if point.shape != (matrix.shape[1],) or not np.all(np.isfinite(point)):
        raise InputDataError(
            f"the reference point {list(point.ravel())} is not {matrix.shape[1]} finite values",
            hint="give one value per objective, in the order of the columns",
        )
    return point


def normalise(objectives, point=None) -> tuple[np.ndarray, np.ndarray | None]:
    """Map each objective to the front's ideal–nadir range: ideal → 0, nadir → 1.

    Parameters
    ----------
    objectives:
        The front, ``n × m``; its ideal and nadir are its column minima and maxima.
    point:
        A reference point to map with the same transformation, or ``None``.

    Returns
    -------
    (normalised objectives, normalised point or None)
        A constant objective (zero range) is only shifted, not divided: it adds the
        same term to every design's distance and cannot change the order.
    """
    matrix = _matrix(objectives)
    ideal, nadir = matrix.min(axis=0), matrix.max(axis=0)
    span = np.where(nadir > ideal, nadir - ideal, 1.0)
    scaled_point = None if point is None else (np.asarray(point, dtype=float) - ideal) / span
    return (matrix - ideal) / span, scaled_point


def minkowski_distance(
    objectives,
    names: Sequence[str],
    weights: Mapping[str, float] | None = None,
    exponent: float = DEFAULT_EXPONENT,
    reference: str | Sequence[float] = "ideal",
    normalised: bool = False,
) -> np.ndarray:
    """``D_i = (Σ_j w_j·|F_ij − F0_j|^p)^(1/p)`` of every row, the weight inside the sum.

    Parameters
    ----------
    objectives:
        The front, ``n × m``, in the objectives' units (per cent for the paper's).
    names:
        The ``m`` column names (``eps_DF``, ``eps_PSD``, ``eps_S``).
    weights:
        ``{objective name: w_j ≥ 0}``; a column without a weight gets 1. Default
        :data:`DEFAULT_WEIGHTS` (the paper's 1000, 1, 1) on the columns it names.
    exponent:
        ``p > 0``; default 3 (the paper's).
    reference:
        ``F0``, see :func:`reference_point`.
    normalised:
        Rank on the front's ideal–nadir range (:func:`normalise`); ``F0`` is
        mapped with the objectives.

    Returns
    -------
    numpy.ndarray
        ``n`` distances, in the (normalised) objectives' units.

    Raises
    ------
    UnknownNameError
        For a weight on an objective that is not a column.
    InputDataError
        For non-finite objectives, a negative weight or a non-positive exponent.
    """
    matrix = _matrix(objectives)
    if len(names) != matrix.shape[1]:
        raise InputDataError(
            f"{len(names)} objective names for {matrix.shape[1]} columns",
            hint="give one name per column of the objective matrix",
        )
    if not (np.isfinite(exponent) and exponent > 0.0):
        raise InputDataError(f"the exponent p = {exponent} is not a positive finite number")
    weight_row = column_weights(names, weights)
    point = reference_point(matrix, reference)
    if normalised:
        matrix, point = normalise(matrix, point)
    terms = weight_row * np.abs(matrix - point) ** exponent
    return terms.sum(axis=1) ** (1.0 / exponent)


def rank_front(
    objectives,
    names: Sequence[str],
    weights: Mapping[str, float] | None = None,
    exponent: float = DEFAULT_EXPONENT,
    reference: str | Sequence[float] = "ideal",
    normalised: bool = False,
) -> dict[str, np.ndarray]:
    """Rank the front by :func:`minkowski_distance` (same parameters).

    Returns
    -------
    dict
        ``{"distance": n floats, "rank": n ints}``, rank 1 the closest to ``F0``;
        equal distances take the order of the rows.
    """
    distance = minkowski_distance(objectives, names, weights, exponent, reference, normalised)
    return {"distance": distance, "rank": _ranks(distance)}


def stability_report(
    objectives,
    names: Sequence[str],
    weights: Mapping[str, float] | None = None,
    exponent: float = DEFAULT_EXPONENT,
    reference: str | Sequence[float] = "ideal",
    normalised: bool = False,
    top: int = 10,
    factor: float = 2.0,
) -> list[dict]:
    """How the top designs change when each weight and ``p`` are multiplied and divided by ``factor``.

    Parameters
    ----------
    objectives, names, weights, exponent, reference, normalised:
        The baseline ranking, as :func:`rank_front`.
    top:
        How many of the best designs to follow; default 10.
    factor:
        The change; default 2 (×2 and ÷2).

    Returns
    -------
    list of dict
        One row per change, each ``{"change": "eps_DF weight x2" | "p /2" | ...,
        "parameter": objective name or "p", "factor": 2.0 or 0.5,
        "top_overlap": designs shared by the two top sets, "kendall_tau": Kendall's
        tau between the two rankings of the baseline's top designs (NaN for fewer
        than two), "max_rank_shift": the largest change of rank of a baseline top
        design}``.
    """
    if not (factor > 1.0 and top >= 1):
        raise InputDataError(f"the factor ({factor}) must exceed 1 and top ({top}) be at least 1")

    def ranking(changed_weights, changed_exponent) -> np.ndarray:
        return rank_front(
            objectives, names, changed_weights, changed_exponent, reference, normalised
        )["rank"]

    baseline = ranking(weights, exponent)
    named_weights = dict(zip(names, column_weights(names, weights), strict=True))
    changes = [
        (name, f"{name} weight", {**named_weights, name: named_weights[name] * f}, exponent, f)
        for name in names
        for f in (factor, 1.0 / factor)
    ]
    changes += [("p", "p", named_weights, exponent * f, f) for f in (factor, 1.0 / factor)]
    best = np.argsort(baseline)[:top]
    rows = []
    for parameter, label, changed_weights, changed_exponent, f in changes:
        ranks = ranking(changed_weights, changed_exponent)
        # Kendall's tau needs two designs; scipy returns NaN for one anyway, with a warning.
        tau = kendalltau(baseline[best], ranks[best])[0] if len(best) > 1 else np.nan
        rows.append(
            {
                "change": f"{label} x{f:g}" if f > 1.0 else f"{label} /{factor:g}",
                "parameter": parameter,
                "factor": float(f),
                "top_overlap": len(set(best) & set(np.argsort(ranks)[:top])),
                "kendall_tau": float(tau),
                "max_rank_shift": int(np.max(np.abs(ranks[best] - baseline[best]))),
            }
        )
    return rows


def _matrix(objectives) -> np.ndarray:
    """The objectives as a finite ``n × m`` float array with ``n ≥ 1``."""
    matrix = np.asarray(objectives, dtype=float)
    if matrix.ndim != 2 or matrix.shape[0] == 0 or matrix.shape[1] == 0:
        raise InputDataError(
            f"the objectives have shape {matrix.shape}, not (designs, objectives)",
            hint="give one row per design and one column per objective",
        )
    if not np.all(np.isfinite(matrix)):
        raise InputDataError(
            "the objectives hold NaN or infinite values",
            hint="leave failed designs out of the front before ranking it",
        )
    return matrix


def column_weights(names: Sequence[str], weights: Mapping[str, float] | None) -> np.ndarray:
    """One weight per column, 1 where none is given; ``None``: the paper's, where they apply."""
    if weights is None:
        weights = {name: w for name, w in DEFAULT_WEIGHTS.items() if name in names}
    for name in weights:
        if name not in names:
            raise UnknownNameError(
                f"a weight is given for '{name}', which is not an objective of the front",
                hint=did_you_mean(name, names, "objectives"),
            )
    values = np.array([float(weights.get(name, 1.0)) for name in names])
    if not np.all(np.isfinite(values) & (values >= 0.0)):
        raise InputDataError(
            f"the weights {dict(zip(names, values, strict=True))} must be finite and ≥ 0"
        )
    return values


def _ranks(distance: np.ndarray) -> np.ndarray:
    """1-based ranks, ties in row order."""
    return rankdata(distance, method="ordinal").astype(int)
