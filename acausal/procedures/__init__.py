"""Generic test procedures that drive an assembly only through its declared signals.

``run_procedure(model, "fv" | "nvh" | "stress", design=..., parameters=..., **options)``
returns the procedure's JSON table; ``design`` (a design mapping or file, see
:mod:`acausal.design`) is decoded into parameter overrides. The assembly declares
the input ``displacement_command`` [m] and the outputs a procedure reads (``force``,
``stroke``, ``rod_acceleration``, ``shim_stress_rebound``,
``shim_stress_compression``); a missing one raises
:class:`acausal.errors.InputDataError` naming it. Further procedures can be
registered under the entry-point group ``acausal.procedures`` (a callable
``(model, parameters=None, **options) -> dict``), or for one process with
:func:`register`.
"""

from __future__ import annotations

from acausal.errors import UnknownNameError, did_you_mean

ENTRY_POINT_GROUP = "acausal.procedures"


def _force_velocity_table(model, parameters=None, **options) -> dict:
    from acausal.procedures.force_velocity import force_velocity

    return force_velocity(model, parameters, **options).to_json()


def _nvh_table(model, parameters=None, **options) -> dict:
    from acausal.procedures.nvh import nvh

    return nvh(model, parameters, **options)


def _stress_table(model, parameters=None, **options) -> dict:
    from acausal.procedures.stress import stress

    return stress(model, parameters, **options)


BUILT_IN = {"fv": _force_velocity_table, "nvh": _nvh_table, "stress": _stress_table}

_REGISTERED_IN_PROCESS: dict = {}


def register(name: str, procedure) -> None:
    """Register ``procedure`` (``(model, parameters=None, **options) -> dict``) as ``name``.

    For notebooks, scripts and tests; a package registers through the
    ``acausal.procedures`` entry-point group instead, so every process finds it.

    Raises
    ------
    ValueError
        If ``name`` is a built-in procedure's.
    """
    if name in BUILT_IN:
        raise ValueError(f"'{name}' is a built-in procedure")
    _REGISTERED_IN_PROCESS[name] = procedure


def available_procedures() -> dict:
    """``{name: callable}``: built-ins, the entry-point group (not yet loaded), this process's."""
    from importlib.metadata import entry_points

    found = dict(BUILT_IN)
    for entry in entry_points(group=ENTRY_POINT_GROUP):
        found.setdefault(entry.name, entry)
    found.update(_REGISTERED_IN_PROCESS)
    return found


def run_procedure(model, name: str, design=None, parameters=None, **options) -> dict:
    """Run procedure ``name`` on a compiled model and return its JSON table.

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
    procedures = available_procedures()
    if name not in procedures:
        raise UnknownNameError(
            f"no procedure '{name}'", hint=did_you_mean(name, procedures, "procedures")
        )
    if design is not None:
        from acausal.design import load_design

        parameters = {**load_design(design, model=model), **(parameters or {})}
    procedure = procedures[name]
    if hasattr(procedure, "load"):
        procedure = procedure.load()
    return procedure(model, parameters=parameters, **options)


__all__ = ["run_procedure", "available_procedures", "register", "ENTRY_POINT_GROUP"]
