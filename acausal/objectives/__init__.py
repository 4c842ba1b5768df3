"""Objectives of a design, in per cent, as plugins.

An objective is any object with

- ``name``: what it is called in studies and output columns (``eps_DF``);
- ``procedures``: the procedures whose tables it reads (``("fv",)``);
- ``defaults`` (optional): ``{setting: default value}`` of every setting it reads;
- ``score(results, reference, settings) -> float``: the objective in per cent,
  lower is better.

``results`` and ``reference`` are ``{procedure name: JSON table}`` as
:func:`acausal.run_procedure` returns them, for the design scored and for the
reference design (by default the paper's case 2); ``settings`` holds the
objective's ``defaults`` overridden by the caller's values.

The built-ins are the paper's three, each term written as the paper's
``sgn(d)·|d/tol|^alpha`` with ``alpha = 1``:

- ``eps_DF`` (force conformity): 100/12 · Σ over the 12 force–velocity points of
  the distance outside [F_min, F_max] of the target band divided by F_max − F_min;
  zero inside the band.
- ``eps_PSD`` (vibration): 100/34 · Σ over f = 70, 80, …, 400 Hz of
  (A − A_ref)/2 dB; signed, negative is quieter than the reference.
- ``eps_S`` (shim stress): 100/6 · Σ over 1.5, 2.0, 2.5 m/s in rebound and
  compression of (σ − σ_ref)/10 MPa; signed, negative is less stressed.

Further objectives are found under the entry-point group ``acausal.objectives``
(``name = "package.module:Objective"``, a class or an instance), or registered
for one process with :func:`register`; the optimiser only ever sees their names
and scores. One module per objective (:mod:`.force_velocity`, :mod:`.vibration`,
:mod:`.stress`), their common pieces in :mod:`.scoring`, the target bands in
:mod:`.band`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from importlib.metadata import EntryPoint
from pathlib import Path
from typing import Any, Protocol

from acausal.errors import UnknownNameError, did_you_mean
from acausal.objectives.force_velocity import ForceConformity
from acausal.objectives.scoring import procedure_table, signed_percent
from acausal.objectives.stress import ShimStress
from acausal.objectives.vibration import VibrationLevel
from acausal.plugins import Registry

__all__ = [
    "DEFAULT_OBJECTIVES",
    "ENTRY_POINT_GROUP",
    "OBJECTIVES",
    "ForceConformity",
    "Objective",
    "ShimStress",
    "VibrationLevel",
    "available_objectives",
    "default_settings",
    "get_objective",
    "prepare_settings",
    "procedure_table",
    "register",
    "score_design",
    "signed_percent",
]

ENTRY_POINT_GROUP = "acausal.objectives"
DEFAULT_OBJECTIVES = ("eps_DF", "eps_PSD", "eps_S")


class Objective(Protocol):
    """What the registry and the optimiser expect of an objective."""

    name: str
    procedures: tuple[str, ...]
    defaults: Mapping[str, Any]

    def score(self, results: Mapping, reference: Mapping | None, settings: Mapping) -> float:
        """The objective of ``results`` against ``reference``, in per cent."""
        ...


#: The objectives by name; an entry point naming a class is instantiated.
OBJECTIVES = Registry(
    ENTRY_POINT_GROUP,
    "objective",
    "objectives",
    UnknownNameError,
    built_in={
        objective.name: objective
        for objective in (ForceConformity(), VibrationLevel(), ShimStress())
    },
    instantiate=True,
)


def register(objective: Objective) -> None:
    """Register an objective under its ``name`` for this process.

    For notebooks, scripts and tests; a package registers through the
    ``acausal.objectives`` entry-point group instead, so every process (and every
    parallel worker) finds it.

    Raises
    ------
    ValueError
        If the name is a built-in objective's.
    """
    OBJECTIVES.register(objective.name, objective)


def available_objectives() -> dict[str, Objective | EntryPoint]:
    """``{name: objective}``: built-ins, the entry-point group (not yet loaded), this process's."""
    return OBJECTIVES.entries()


def get_objective(name: str) -> Objective:
    """The objective called ``name``, its entry point loaded (a class is instantiated).

    Raises
    ------
    UnknownNameError
        For an unknown name (naming the closest ones), or an entry point that
        cannot be loaded.
    """
    return OBJECTIVES.get(name)


def _defaults(objective: Objective) -> Mapping[str, Any]:
    return getattr(objective, "defaults", {})


def default_settings(names: Iterable[str] = DEFAULT_OBJECTIVES) -> dict[str, Any]:
    """Every setting the objectives ``names`` read, with its default value."""
    settings: dict[str, Any] = {}
    for name in names:
        settings.update(_defaults(get_objective(name)))
    return settings


def prepare_settings(
    names: Iterable[str], settings: Mapping | None, referring: Path | None = None
) -> dict[str, Any]:
    """The objectives' settings with the defaults filled in and the files they name read.

    An objective may have ``prepare(settings, referring) -> settings`` that turns a
    setting naming a file into its data (``eps_DF`` reads its band), so that worker
    processes and cluster workers receive data, not a path on the driver's disk.

    Parameters
    ----------
    names:
        The objective names.
    settings:
        Overrides of the defaults.
    referring:
        The file the settings are written in: relative file names are looked for beside it first.
    """
    prepared = {**default_settings(names), **(settings or {})}
    for name in names:
        prepare = getattr(get_objective(name), "prepare", None)
        if prepare is not None:
            prepared = prepare(prepared, referring)
    return prepared


def score_design(
    results: Mapping,
    reference: Mapping | None,
    names: Iterable[str] = DEFAULT_OBJECTIVES,
    settings: Mapping | None = None,
) -> dict[str, float]:
    """Score one design on the objectives ``names``.

    Parameters
    ----------
    results:
        ``{procedure name: JSON table}`` of the design.
    reference:
        The same for the reference design (``None`` if no objective needs one).
    names:
        Objective names, built-in or registered; default the paper's three.
    settings:
        Overrides of the objectives' defaults (see :func:`default_settings`);
        one mapping for all, so a shared setting such as ``alpha`` applies to each.

    Returns
    -------
    dict
        ``{name: value in per cent}`` in the order of ``names``.

    Raises
    ------
    UnknownNameError
        For an unknown objective, or a setting that none of them reads.
    InputDataError
        For a procedure table missing from ``results`` or ``reference``.
    """
    objectives = {name: get_objective(name) for name in names}
    settings = dict(settings or {})
    known = {key for objective in objectives.values() for key in _defaults(objective)}
    for key in settings:
        if key not in known:
            raise UnknownNameError(
                f"none of the objectives {', '.join(objectives)} reads the setting '{key}'",
                hint=did_you_mean(key, known, "settings"),
            )
    scores = {}
    for name, objective in objectives.items():
        for procedure in objective.procedures:
            procedure_table(results, procedure, name, "design")
        scores[name] = float(
            objective.score(results, reference, {**_defaults(objective), **settings})
        )
    return scores
