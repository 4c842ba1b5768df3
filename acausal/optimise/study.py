"""Studies: what to search, how to evaluate a design and how long to search, as one YAML file.

A study file reads::

    description: the paper's study
    assembly: ../monotube_on_rig.yaml
    design_space: ../../catalogs/paper_table6.yaml
    objectives: [eps_DF, eps_PSD, eps_S]
    objective_settings: {alpha: 1}          # optional: overrides of the objectives' defaults
    procedures: {fv: {}, nvh: {duration: 26}, stress: {}}   # name: options
    reference: ../../catalogs/paper_case2.yaml  # optional: a design file of the same space
    algorithm: {name: nsga2, population: 40}    # or sms-emoa
    budget: 200                                 # unique designs simulated for the study
    seed: 1
    decision: {exponent: 3, reference: ideal}   # optional: how the front is ranked
    free: [x1, x2, x3, x4]      # optional: search these; the others stay at the reference's codes

Paths resolve against the study file's folder first, as every path in the
project does. The reference design's procedure results are the reference of
the signed objectives (eps_PSD, eps_S), so it scores 0 on them.

The settings hash names everything besides the model and the design that
changes an evaluation's result: the procedures and their options, the
objectives and their settings, the reference design's codes and the fixed
parameter overrides (``--set-file``). Two studies with the same model and
settings hash share their evaluations in a store.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from acausal.design.space import DESIGN_KEYS, DesignSpace
from acausal.errors import (
    AcausalError,
    InputDataError,
    Location,
    SchemaError,
    UnknownNameError,
    did_you_mean,
)
from acausal.model.names import check_name, check_names, shown
from acausal.model.paths import resolve_path
from acausal.model.schema import (
    check_keys,
    expect_mapping,
    expect_number,
    expect_sequence,
    expect_string,
)
from acausal.model.yaml_source import load_yaml
from acausal.objectives import get_objective, prepare_settings
from acausal.optimise.decision import Decision, parse_decision
from acausal.procedures import available_procedures

__all__ = ["ALGORITHMS", "Study", "load_study"]

STUDY_KEYS = (
    "description",
    "assembly",
    "design_space",
    "objectives",
    "objective_settings",
    "procedures",
    "reference",
    "algorithm",
    "budget",
    "seed",
    "decision",
    "free",
)
ALGORITHM_KEYS = ("name", "population")
ALGORITHMS = ("nsga2", "sms-emoa")


@dataclass(frozen=True)
class Study:
    """A parsed study file. Create it with :func:`load_study`.

    Attributes
    ----------
    path:
        The study file, resolved.
    name:
        The file's stem (``paper`` for ``paper.yaml``): the default output folder's name.
    description:
        What the study is, in words.
    assembly:
        The assembly file evaluated.
    space:
        The design space searched.
    objectives:
        The objective names, in column order.
    objective_settings:
        Overrides of the objectives' default settings.
    procedures:
        ``{procedure name: options}``, run in this order for every design.
    reference_codes:
        The reference design's 1-based codes of :attr:`variables`, or ``None``.
    algorithm:
        ``"nsga2"`` or ``"sms-emoa"``.
    population:
        The algorithm's population size.
    budget:
        How many unique designs may be simulated for the study.
    seed:
        The algorithm's random seed.
    parameters:
        Fixed parameter overrides ``{path: SI value}`` applied to every design.
    objective_data:
        The objectives' settings as they score: defaults filled in, files read
        (the band), so the study travels to workers as data.
    decision:
        How the front is ranked (:mod:`acausal.optimise.decision`).
    fixed_codes:
        ``{variable: code}`` of the design space's variables not searched (those
        not in ``free:``), at the reference design's codes; empty when all are free.
    """

    path: Path
    name: str
    description: str
    assembly: Path
    space: DesignSpace
    objectives: tuple[str, ...]
    objective_settings: dict[str, Any]
    procedures: dict[str, dict[str, Any]]
    reference_codes: tuple[int, ...] | None
    algorithm: str
    population: int
    budget: int
    seed: int
    parameters: dict[str, float] = field(default_factory=dict)
    objective_data: dict[str, Any] = field(default_factory=dict)
    decision: Decision = field(default_factory=Decision)
    fixed_codes: dict[str, int] = field(default_factory=dict)

    @property
    def variables(self) -> list[str]:
        """The searched design variables' names, in the order of the codes."""
        return [name for name in self.space.variables if name not in self.fixed_codes]

    @property
    def levels(self) -> list[int]:
        """How many values each searched variable has, in the order of the codes."""
        return [len(self.space.variables[name].values) for name in self.variables]

    def settings_hash(self) -> str:
        """The hash of the procedures, objectives, their settings, the reference and the fixed parameters."""
        settings = {
            "procedures": self.procedures,
            "objectives": list(self.objectives),
            "objective_settings": self.objective_settings,
            "reference": None if self.reference_codes is None else list(self.reference_codes),
            "parameters": self.parameters,
        }
        if self.fixed_codes:  # only then, so a study searching every variable keeps its hash
            settings["fixed"] = self.fixed_codes
        text = json.dumps(settings, sort_keys=True, separators=(",", ":"), default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:32]

    def written_values(self, codes: Sequence[int]) -> dict[str, float | str]:
        """``{variable: value}`` of a design, in the design space's units (as the catalogue writes it)."""
        return {
            name: self.space.variables[name].values[code - 1]
            for name, code in zip(self.variables, codes, strict=True)
        }

    def overrides(self, codes: Sequence[int]) -> dict[str, float]:
        """The parameter overrides ``{path: SI value}`` of a design, the fixed codes and parameters included."""
        searched = dict(zip(self.variables, (int(c) for c in codes), strict=True))
        design = self.space.decode({**self.fixed_codes, **searched})
        return {**design, **self.parameters}


def load_study(path: str | os.PathLike, parameters: Mapping[str, float] | None = None) -> Study:
    """Read and check a study file.

    Parameters
    ----------
    path:
        The study file; a relative path resolves as every assembly path does.
    parameters:
        Fixed parameter overrides ``{path: SI value}`` (``--set-file``) for every design.

    Raises
    ------
    AcausalError
        For a missing file, malformed YAML, a wrong shape, an unknown procedure,
        objective, setting or algorithm, a reference design of another design
        space, or a fixed parameter on a design variable's slot; each names the
        file and line.
    """
    document = load_yaml(resolve_path(path, None, kind="assembly", where=Location(file=str(path))))
    data = document.data
    check_keys(
        data,
        STUDY_KEYS,
        "study",
        required=("assembly", "design_space", "objectives", "procedures", "budget"),
    )

    def file(key: str, kind: str) -> Path:
        location = data.location_of(key)
        return resolve_path(
            expect_string(data[key], key, location), document.path, kind, where=location
        )

    space = DesignSpace.load(file("design_space", "catalogue"))
    procedures = _procedures(data)
    objectives = _objectives(data, procedures)
    settings = dict(
        expect_mapping(
            data.get("objective_settings", {}),
            "objective_settings",
            data.location_of("objective_settings"),
        )
    )
    check_names(settings, "objective_settings", data.location_of("objective_settings"))
    _check_settings(data, objectives, settings)
    algorithm = expect_mapping(
        data.get("algorithm", {}), "algorithm", data.location_of("algorithm")
    )
    check_keys(algorithm, ALGORITHM_KEYS, "algorithm")
    name = algorithm.get("name", "nsga2")
    if name not in ALGORITHMS:
        raise UnknownNameError(
            f"no algorithm {shown(name)}",
            algorithm.location_of("name"),
            hint=did_you_mean(str(name), ALGORITHMS, "algorithms"),
        )
    fixed = dict(parameters or {})
    _refuse_fixed_design_slots(space, fixed)
    reference = (
        _design_codes(file("reference", "catalogue"), data.location_of("reference"), space)
        if data.get("reference") is not None
        else None
    )
    fixed_codes = _fixed_codes(data, space, reference)
    searched = [name for name in space.variables if name not in fixed_codes]

    def searched_codes(codes, where) -> tuple[int, ...] | None:
        """A design's codes of the searched variables; it must lie in the searched sub-space."""
        if codes is None:
            return None
        full = dict(zip(space.variables, codes, strict=True))
        differing = [name for name, code in fixed_codes.items() if full[name] != code]
        if differing:
            raise SchemaError(
                f"the design differs from the reference in {', '.join(differing)}, "
                "which the study does not search",
                where,
                hint="give a design with the reference's codes there, or add them to 'free'",
            )
        return tuple(full[name] for name in searched)

    return Study(
        path=document.path,
        name=document.path.stem,
        description=str(data.get("description", "")).strip(),
        assembly=file("assembly", "assembly"),
        space=space,
        objectives=objectives,
        objective_settings=settings,
        procedures=procedures,
        reference_codes=searched_codes(reference, data.location_of("reference")),
        algorithm=name,
        population=_whole_number(algorithm, "population", "algorithm.population", 40, minimum=2),
        budget=_whole_number(data, "budget", "budget", None, minimum=1),
        seed=_whole_number(data, "seed", "seed", 1, minimum=0),
        parameters=fixed,
        objective_data=_prepared(data, objectives, settings, document.path),
        decision=parse_decision(
            data.get("decision"),
            objectives,
            lambda name, where: searched_codes(
                _design_codes(
                    resolve_path(name, document.path, "catalogue", where=where), where, space
                ),
                where,
            ),
        ),
        fixed_codes=fixed_codes,
    )


def _whole_number(mapping, key: str, what: str, default, minimum: int) -> int:
    if key not in mapping:
        return default
    location = mapping.location_of(key)
    number = expect_number(mapping[key], what, location)
    if number != int(number) or number < minimum:
        raise SchemaError(
            f"'{what}' must be a whole number of at least {minimum}, not {number:g}", location
        )
    return int(number)


def _procedures(data) -> dict[str, dict[str, Any]]:
    raw = expect_mapping(data["procedures"], "procedures", data.location_of("procedures"))
    if not raw:
        raise SchemaError(
            "'procedures' is empty", data.location_of("procedures"), "name at least one"
        )
    known = available_procedures()
    procedures = {}
    for name, options in check_names(raw, "procedures", data.location_of("procedures")).items():
        if name not in known:
            raise UnknownNameError(
                f"no procedure '{name}'",
                raw.location_of(name),
                hint=did_you_mean(str(name), known, "procedures"),
            )
        procedures[name] = dict(
            expect_mapping(options or {}, f"procedures.{name}", raw.location_of(name))
        )
    return procedures


def _objectives(data, procedures) -> tuple[str, ...]:
    raw = expect_sequence(data["objectives"], "objectives", data.location_of("objectives"))
    if len(raw) < 2:
        raise SchemaError(
            "a study needs at least two objectives",
            data.location_of("objectives"),
            "list them, e.g. [eps_DF, eps_PSD, eps_S]",
        )
    names = []
    for index, item in enumerate(raw):
        location = raw.location_of(index)
        what = f"objectives[{index + 1}]"
        name = check_name(expect_string(item, what, location), what, location)
        try:
            objective = get_objective(name)
        except UnknownNameError as error:
            raise UnknownNameError(error.message, location, error.hint) from None
        missing = [p for p in objective.procedures if p not in procedures]
        if missing:
            raise SchemaError(
                f"objective '{name}' reads the procedure(s) {', '.join(missing)}, "
                "which the study does not run",
                location,
                hint=f"add {', '.join(f'{p}: {{}}' for p in missing)} under 'procedures'",
            )
        names.append(name)
    return tuple(names)


def _check_settings(data, objectives, settings) -> None:
    known = {key for name in objectives for key in getattr(get_objective(name), "defaults", {})}
    for key in settings:
        if key not in known:
            raise UnknownNameError(
                f"none of the objectives {', '.join(objectives)} reads the setting '{key}'",
                data["objective_settings"].location_of(key),
                hint=did_you_mean(str(key), known, "settings"),
            )


def _prepared(data, objectives, settings, path: Path) -> dict[str, Any]:
    """The objectives' settings as data, a file they name read now and located at the study."""
    try:
        return prepare_settings(objectives, settings, path)
    except AcausalError as error:
        if error.location is not None and error.location.file != str(path):
            raise  # an error inside the named file names its own place
        where = data.location_of("objective_settings") if "objective_settings" in data else None
        raise type(error)(error.message, where or error.location, error.hint) from None


def _fixed_codes(data, space: DesignSpace, reference) -> dict[str, int]:
    """``{variable: reference code}`` of the variables a ``free:`` list leaves out."""
    if data.get("free") is None:
        return {}
    location = data.location_of("free")
    raw = expect_sequence(data["free"], "free", location)
    names = [
        check_name(
            expect_string(item, f"free[{i + 1}]", raw.location_of(i)),
            f"free[{i + 1}]",
            raw.location_of(i),
        )
        for i, item in enumerate(raw)
    ]
    for index, name in enumerate(names):
        if name not in space.variables:
            raise UnknownNameError(
                f"free: no design variable '{name}' in {space.path}",
                raw.location_of(index),
                hint=did_you_mean(name, space.variables, "variables"),
            )
    if not names:
        raise SchemaError("'free' is empty", location, hint="name the variables to search")
    if reference is None:
        raise SchemaError(
            "'free' leaves variables at the reference design's codes, but the study has no reference",
            location,
            hint="add reference: a design file of the design space",
        )
    full = dict(zip(space.variables, reference, strict=True))
    return {name: code for name, code in full.items() if name not in names}


def _design_codes(path: Path, where: Location, space: DesignSpace) -> tuple[int, ...]:
    """The codes of the design file ``path`` (named at ``where``), checked to be a design of ``space``."""
    design = load_yaml(path).data
    check_keys(design, DESIGN_KEYS, "design", required=("design_space", "codes"))
    location = design.location_of("design_space")
    written = expect_string(design["design_space"], "design_space", location)
    if resolve_path(written, path, "catalogue", where=location) != space.path:
        raise InputDataError(
            f"the design {path} is a design of {written}, not of the study's "
            f"design space {space.path}",
            where,
            hint="give a design of the study's design space",
        )
    codes = expect_mapping(design["codes"], "codes", design.location_of("codes"))
    space.decode(codes)  # checks every code, naming the line
    return tuple(int(codes[name]) for name in space.variables)


def _refuse_fixed_design_slots(space: DesignSpace, parameters: Mapping[str, float]) -> None:
    """A fixed value on a design variable's slot would silently make the variable inert."""
    for variable in space.variables.values():
        for slot in variable.slots:
            if slot in parameters:
                raise InputDataError(
                    f"the fixed parameters set '{slot}', a slot of design variable "
                    f"'{variable.name}'",
                    variable.location,
                    hint="leave design slots out of --set-file",
                )
