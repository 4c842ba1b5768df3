"""A procedure run on a design: the design decoded into parameter overrides, then the procedure.

This is :func:`acausal.run_procedure`. The procedures themselves take parameters
only (:func:`acausal.procedures.run_procedure`), so they know nothing of designs.
"""

from __future__ import annotations

from acausal import procedures
from acausal.design.space import load_design

__all__ = ["run_procedure"]


def run_procedure(model, name: str, design=None, parameters=None, **options) -> dict:
    """Run procedure ``name`` on a compiled model, at a design, and return its JSON table.

    Parameters
    ----------
    model:
        A :class:`acausal.simulate.model.CompiledModel` (anything with ``inputs``,
        ``outputs`` and ``simulate``).
    name:
        ``"fv"`` (force–velocity), ``"nvh"`` or ``"stress"``, or a registered plugin.
    design:
        A design mapping ``{"design_space": PATH, "codes": {variable: code}}`` or the
        path of a design file (:func:`acausal.design.load_design`); its decoded
        values are parameter overrides, and its slots must be parameters of ``model``.
    parameters:
        Parameter overrides for every run; they win over the design's values.
    options:
        Passed to the procedure (e.g. ``velocities=``, ``duration=``, ``cycles=``).
    """
    if design is not None:
        parameters = {**load_design(design, model=model), **(parameters or {})}
    return procedures.run_procedure(model, name, parameters=parameters, **options)
