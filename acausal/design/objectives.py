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
and scores.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from importlib.metadata import EntryPoint, entry_points
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from acausal.design.band import ForceVelocityBand, load_force_velocity_band
from acausal.errors import InputDataError, Location, UnknownNameError, did_you_mean
from acausal.model.paths import resolve_path
from acausal.procedures.force_velocity import DIRECTIONS

__all__ = [
    "DEFAULT_OBJECTIVES",
    "ENTRY_POINT_GROUP",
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
# The paper's error-metric exponent: linear in the distance.
DEFAULT_ALPHA = 1.0


class Objective(Protocol):
    """What the registry and the optimiser expect of an objective."""

    name: str
    procedures: tuple[str, ...]
    defaults: Mapping[str, Any]

    def score(self, results: Mapping, reference: Mapping | None, settings: Mapping) -> float:
        """The objective of ``results`` against ``reference``, in per cent."""
        ...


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


class ForceConformity:
    """``eps_DF`` [%]: how far the force–velocity points lie outside the target band.

    eps_DF = 100/N · Σ_points (distance outside [F_min, F_max] / (F_max − F_min))^alpha,
    N the number of band points (12 in the paper's Tables 4 and 5); zero inside the
    band. Forces are magnitudes [N], matched to band points by target velocity
    [m/s] and direction. The reference design is not used.

    Settings
    --------
    band:
        The band file (resolved as every catalogue path) or a loaded
        :class:`~acausal.design.band.ForceVelocityBand`; default ``paper_fv_band.yaml``,
        the installed ``catalogs/paper_fv_band.yaml`` (found from any working directory).
    alpha:
        The error-metric exponent; default 1.
    """

    name = "eps_DF"
    procedures = ("fv",)
    defaults = {"band": "paper_fv_band.yaml", "alpha": DEFAULT_ALPHA}

    def prepare(self, settings: Mapping, referring: Path | None) -> dict:
        """``settings`` with the band file read, looked for first beside ``referring`` (a study file)."""
        band = settings["band"]
        if isinstance(band, ForceVelocityBand):
            return dict(settings)
        where = Location(file=str(referring) if referring else str(band))
        path = resolve_path(str(band), referring, kind="catalogue", where=where)
        return {**settings, "band": load_force_velocity_band(path)}

    def score(self, results, reference, settings) -> float:
        table = procedure_table(results, "fv", self.name, "design")
        band = settings["band"]
        if not isinstance(band, ForceVelocityBand):
            band = load_force_velocity_band(band)
        deviations = []
        for point in band.points:
            force = _force_at(table, point.velocity, point.direction, band)
            width = point.maximum - point.minimum
            if width <= 0.0:
                raise InputDataError(
                    f"band {band.path}: {point.direction} at {point.velocity:g} m/s has no width "
                    f"(min = max = {point.minimum:g} N)",
                    hint="eps_DF divides by F_max - F_min; give the point a tolerance",
                )
            outside = max(point.minimum - force, force - point.maximum, 0.0)
            deviations.append(outside / width)
        return signed_percent(deviations, settings["alpha"])


def _force_at(table: Mapping, velocity: float, direction: str, band: ForceVelocityBand) -> float:
    """The force [N] of the fv table at a band point's velocity and direction."""
    velocities = [float(v) for v in table["velocity"]]
    for index, candidate in enumerate(velocities):
        # The table echoes the requested target velocities, so equality up to rounding.
        if math.isclose(candidate, velocity, rel_tol=1e-9, abs_tol=1e-12):
            return float(table[direction][index])
    raise InputDataError(
        f"the fv table has no point at {velocity:g} m/s, a velocity of the band {band.path} "
        f"(table velocities: {', '.join(f'{v:g}' for v in velocities)})",
        hint=f"run fv with velocities={list(band.velocities)}",
    )


class VibrationLevel:
    """``eps_PSD`` [%]: the rod-acceleration PSD against the reference design's.

    eps_PSD = 100/34 · Σ_f sgn(d)·|d|^alpha with d = (A_f − A_ref,f)/tol_dB over
    f = 70, 80, …, 400 Hz, A the PSD level [dB re 1 (m/s²)²/Hz]. The paper prints
    1/(b − a) before the sum (a = 70, b = 400 Hz); we take the mean over the 34
    points, so the value does not depend on the frequency step. Signed: negative is
    quieter than the reference, which scores 0 against itself.

    Settings
    --------
    psd_tolerance_dB:
        tol_dB; default 2 dB.
    frequency_range_Hz:
        ``(a, b)``, the frequencies scored, both included; default (70, 400) Hz.
    alpha:
        The error-metric exponent; default 1.
    """

    name = "eps_PSD"
    procedures = ("nvh",)
    defaults = {
        "psd_tolerance_dB": 2.0,
        "frequency_range_Hz": (70.0, 400.0),
        "alpha": DEFAULT_ALPHA,
    }

    def score(self, results, reference, settings) -> float:
        levels = _matched_series(
            self.name, results, reference, "nvh", "frequency", ("psd_dB",), "Hz"
        )
        low, high = settings["frequency_range_Hz"]
        chosen = [(f, a, ref) for f, _, a, ref in levels if low <= f <= high]
        if not chosen:
            raise InputDataError(
                f"objective '{self.name}': the nvh table has no frequency in {low:g}-{high:g} Hz",
                hint="check the setting frequency_range_Hz",
            )
        tolerance = settings["psd_tolerance_dB"]
        return signed_percent(((a - ref) / tolerance for _, a, ref in chosen), settings["alpha"])


class ShimStress:
    """``eps_S`` [%]: the peak shim bending stresses against the reference design's.

    eps_S = 100/6 · Σ sgn(d)·|d|^alpha with d = (σ − σ_ref)/tol_MPa over the stress
    table's velocities (1.5, 2.0, 2.5 m/s) in rebound and compression, σ the peak
    stress [MPa] of that direction's stack. Signed: negative is less stressed than
    the reference, which scores 0 against itself.

    Settings
    --------
    stress_tolerance_MPa:
        tol_MPa; default 10 MPa.
    alpha:
        The error-metric exponent; default 1.
    """

    name = "eps_S"
    procedures = ("stress",)
    defaults = {"stress_tolerance_MPa": 10.0, "alpha": DEFAULT_ALPHA}

    def score(self, results, reference, settings) -> float:
        columns = tuple(f"{direction}_MPa" for direction in DIRECTIONS)
        stresses = _matched_series(
            self.name, results, reference, "stress", "velocity", columns, "m/s"
        )
        tolerance = settings["stress_tolerance_MPa"]
        return signed_percent(
            ((value - ref) / tolerance for *_, value, ref in stresses), settings["alpha"]
        )


def _matched_series(objective, results, reference, procedure, axis, columns, unit):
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


BUILT_IN: dict[str, Objective] = {
    objective.name: objective for objective in (ForceConformity(), VibrationLevel(), ShimStress())
}

_REGISTERED_IN_PROCESS: dict[str, Objective] = {}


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
    if objective.name in BUILT_IN:
        raise ValueError(f"'{objective.name}' is a built-in objective")
    _REGISTERED_IN_PROCESS[objective.name] = objective


def available_objectives() -> dict[str, Objective | EntryPoint]:
    """``{name: objective}``: built-ins, the entry-point group (not yet loaded), this process's."""
    found: dict[str, Objective | EntryPoint] = dict(BUILT_IN)
    for entry in entry_points(group=ENTRY_POINT_GROUP):
        found.setdefault(entry.name, entry)
    found.update(_REGISTERED_IN_PROCESS)
    return found


def get_objective(name: str) -> Objective:
    """The objective called ``name``, its entry point loaded (a class is instantiated).

    Raises
    ------
    UnknownNameError
        For an unknown name (naming the closest ones), or an entry point that
        cannot be loaded.
    """
    known = available_objectives()
    if name not in known:
        raise UnknownNameError(
            f"no objective '{name}'", hint=did_you_mean(name, known, "objectives")
        )
    objective = known[name]
    if isinstance(objective, EntryPoint):
        try:
            objective = objective.load()
        except (ImportError, AttributeError) as error:
            raise UnknownNameError(
                f"objective '{name}' is registered as '{objective.value}' but cannot be "
                f"loaded: {error}",
                hint="reinstall the package that provides it (pip install -e .)",
            ) from error
        if isinstance(objective, type):
            objective = objective()
    return objective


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
