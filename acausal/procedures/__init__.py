"""Generic test procedures that drive an assembly only through its declared signals.

``run_procedure(model, "fv" | "nvh" | "stress", parameters=..., **options)``
returns the procedure's JSON table (:func:`acausal.run_procedure` takes a design
too, and decodes it into parameters first). The assembly declares the input
``displacement_command`` [m] and the outputs a procedure reads (``force``,
``stroke``, ``rod_acceleration``, ``shim_stress_rebound``,
``shim_stress_compression``); a missing one raises
:class:`acausal.errors.InputDataError` naming it. Further procedures can be
registered under the entry-point group ``acausal.procedures`` (a callable
``(model, parameters=None, **options) -> dict``), or for one process with
:func:`register`.
"""

from __future__ import annotations

from acausal.errors import UnknownNameError
from acausal.plugins import Registry

ENTRY_POINT_GROUP = "acausal.procedures"


def _force_velocity_table(model, parameters=None, **options) -> dict:
    # deferred: the procedures import the simulator (numba); naming them must not.
    from acausal.procedures.force_velocity import force_velocity

    return force_velocity(model, parameters, **options).to_json()


def _nvh_table(model, parameters=None, **options) -> dict:
    # deferred: the procedures import the simulator (numba); naming them must not.
    from acausal.procedures.nvh import nvh

    return nvh(model, parameters, **options)


def _stress_table(model, parameters=None, **options) -> dict:
    # deferred: the procedures import the simulator (numba); naming them must not.
    from acausal.procedures.stress import stress

    return stress(model, parameters, **options)


BUILT_IN = {"fv": _force_velocity_table, "nvh": _nvh_table, "stress": _stress_table}

#: The procedures by name.
PROCEDURES = Registry(
    ENTRY_POINT_GROUP, "procedure", "procedures", UnknownNameError, built_in=BUILT_IN
)


def register(name: str, procedure) -> None:
    """Register ``procedure`` (``(model, parameters=None, **options) -> dict``) as ``name``.

    For notebooks, scripts and tests; a package registers through the
    ``acausal.procedures`` entry-point group instead, so every process finds it.

    Raises
    ------
    ValueError
        If ``name`` is a built-in procedure's.
    """
    PROCEDURES.register(name, procedure)


def available_procedures() -> dict:
    """``{name: callable}``: built-ins, the entry-point group (not yet loaded), this process's."""
    return PROCEDURES.entries()


def run_procedure(model, name: str, parameters=None, **options) -> dict:
    """Run procedure ``name`` on a compiled model and return its JSON table.

    Parameters
    ----------
    model:
        A :class:`acausal.simulate.model.CompiledModel` (anything with ``inputs``,
        ``outputs`` and ``simulate``).
    name:
        ``"fv"`` (force–velocity), ``"nvh"`` or ``"stress"``, or a registered plugin.
    parameters:
        Parameter overrides for every run.
    options:
        Passed to the procedure (e.g. ``velocities=``, ``duration=``, ``cycles=``).

    Raises
    ------
    UnknownNameError
        For an unknown procedure (naming the closest ones), or an entry point
        that cannot be loaded.
    """
    return PROCEDURES.get(name)(model, parameters=parameters, **options)


__all__ = [
    "ENTRY_POINT_GROUP",
    "PROCEDURES",
    "available_procedures",
    "register",
    "run_procedure",
]
