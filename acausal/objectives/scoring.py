"""What every objective is built of: a procedure's table, the signed per-cent mean, matched series."""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

from acausal.errors import InputDataError

__all__ = ["DEFAULT_ALPHA", "matched_series", "procedure_table", "signed_percent"]

# The paper's error-metric exponent: linear in the distance.
DEFAULT_ALPHA = 1.0


def procedure_table(tables: Mapping | None, procedure: str, objective: str, whose: str) -> dict:
    """The JSON table of ``procedure`` in ``tables``, or a clear error.

    Parameters
    ----------
    tables:
        ``{procedure name: JSON table}``.
    procedure:
        The procedure the objective reads (``"fv"``).
    objective:
        The objective's name, for the message.
    whose:
        ``"design"`` or ``"reference"``, for the message.

    Raises
    ------
    InputDataError
        If ``tables`` is missing or holds no table of ``procedure``.
    """
    if tables is None or procedure not in tables:
        held = ", ".join(sorted(tables)) if tables else "none"
        raise InputDataError(
            f"objective '{objective}' needs the {whose}'s '{procedure}' table (given: {held})",
            hint=f"run acausal.run_procedure(model, '{procedure}', ...) for the {whose} first",
        )
    return tables[procedure]


def signed_percent(deviations: Iterable[float], alpha: float) -> float:
    """100 · mean of ``sgn(d)·|d|^alpha`` over deviations ``d`` already divided by their tolerance."""
    d = np.asarray(list(deviations), dtype=float)
    return float(100.0 * np.mean(np.sign(d) * np.abs(d) ** alpha))


def matched_series(objective, results, reference, procedure, axis, columns, unit):
    """``[(axis value, column, design value, reference value)]`` over both tables' rows.

    The design's and the reference's tables must share the axis (frequencies,
    velocities): a deviation between different test points means nothing.
    """
    design = procedure_table(results, procedure, objective, "design")
    target = procedure_table(reference, procedure, objective, "reference")
    axis_values = [float(v) for v in design[axis]]
    reference_axis = [float(v) for v in target[axis]]
    if len(axis_values) != len(reference_axis) or not np.allclose(axis_values, reference_axis):
        raise InputDataError(
            f"objective '{objective}': the design's {procedure} table is at {axis} "
            f"{axis_values} {unit} but the reference's at {reference_axis} {unit}",
            hint=f"run {procedure} with the same options for the design and the reference",
        )
    return [
        (value, column, float(design[column][index]), float(target[column][index]))
        for column in columns
        for index, value in enumerate(axis_values)
    ]
