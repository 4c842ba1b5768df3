"""Design spaces: integer codes for named parameter slots of an assembly.

A design space file reads::

    description: the paper's Table 6
    assembly: assemblies/monotube_on_rig.yaml    # optional: whose slots these are
    variables:
      x1: {slot: damper.compression_valve.shim_thickness, unit: mm,
           values: [0.10, 0.15, 0.20], description: compression shim thickness}
      x2: {slots: {damper.rebound_valve.shim_thickness: thickness,
                   damper.rebound_valve.youngs_modulus: youngs_modulus},
           values: [{catalogue: shims.yaml#0.20mm-51CrV4},
                    {catalogue: shims.yaml#0.25mm-51CrV4}]}

A variable either sets one ``slot`` to bare numbers in a declared ``unit``, or
chooses among catalogue entries (:mod:`acausal.design.catalogue`), setting each
slot of ``slots`` to the named property of the chosen entry. A design is one
integer code per variable, 1-based into ``values``; decoding turns it into
``{slot: value in SI}``, parameter overrides for a compiled model, so a new
design never recompiles. A design file reads
``{design_space: catalogs/paper_table6.yaml, codes: {x1: 2, ...}}``; its
``design_space`` resolves as every path in the project does (the file's folder,
the working directory, then the installed ``assemblies/`` and ``catalogs/``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from numbers import Integral
from pathlib import Path

from acausal.design.catalogue import load_entry
from acausal.design.units import to_si
from acausal.errors import InputDataError, Location, SchemaError, UnknownNameError, did_you_mean
from acausal.model.names import PATH, check_name, check_names, shown
from acausal.model.paths import resolve_path
from acausal.model.schema import (
    check_keys,
    describe_value,
    expect_mapping,
    expect_number,
    expect_sequence,
    expect_string,
)
from acausal.model.yaml_source import load_yaml

__all__ = ["DesignSpace", "DesignVariable", "load_design"]

SPACE_KEYS = ("description", "assembly", "variables", "notes")
VARIABLE_KEYS = ("slot", "slots", "unit", "values", "description", "note")
DESIGN_KEYS = ("design_space", "codes", "description")


@dataclass(frozen=True)
class DesignVariable:
    """One variable of a design space.

    Attributes
    ----------
    name:
        The variable's name in the file (``x1``).
    slots:
        The parameter paths it sets (``damper.compression_valve.shim_thickness``).
    unit:
        The unit ``values`` are written in; ``"entry"`` for catalogue entries.
    values:
        The values as written, code 1 first: numbers, or catalogue entry names.
    settings:
        Per code, the overrides ``{slot: SI value}`` it stands for.
    description:
        What the variable is, in words.
    location:
        Where the variable was declared.
    """

    name: str
    slots: tuple[str, ...]
    unit: str
    values: tuple[float | str, ...]
    settings: tuple[dict[str, float], ...]
    description: str
    location: Location

    def decode(self, code, location: Location | None = None) -> dict[str, float]:
        """The overrides ``{slot: SI value}`` of ``code`` (1-based).

        Parameters
        ----------
        code:
            An integer from 1 to ``len(values)``.
        location:
            Where the code was written, if known; else the variable's declaration.

        Raises
        ------
        InputDataError
            If ``code`` is not an integer or is out of range.
        """
        where = location or self.location
        count = len(self.values)
        hint = f"'{self.name}' has {count} values in {self.location.file}: give a code 1 to {count}"
        if isinstance(code, bool) or not isinstance(code, Integral):
            raise InputDataError(
                f"design variable '{self.name}': the code must be a whole number, "
                f"but it is {describe_value(code)}",
                location=where,
                hint=hint,
            )
        if not 1 <= code <= count:
            raise InputDataError(
                f"design variable '{self.name}': code {code} is out of range", where, hint
            )
        return self.settings[code - 1]


@dataclass(frozen=True)
class DesignSpace:
    """A parsed design space file. Create it with :meth:`DesignSpace.load`.

    Attributes
    ----------
    path:
        The file, resolved.
    description:
        What the space is, in words.
    assembly:
        The assembly whose slots the variables are, if the file names one.
    variables:
        ``{name: DesignVariable}`` in the order written.
    """

    path: Path
    description: str
    assembly: Path | None
    variables: dict[str, DesignVariable]

    @classmethod
    def load(cls, path: str | os.PathLike) -> DesignSpace:
        """Read a design space file; a relative path resolves as the package documents.

        Raises
        ------
        MissingFileError, YamlSyntaxError, SchemaError, UnknownNameError
            For a missing file, malformed YAML, a wrong shape or an unknown unit;
            each names the file and line.
        """
        where = Location(file=str(path))
        document = load_yaml(resolve_path(path, None, kind="catalogue", where=where))
        data = document.data
        check_keys(data, SPACE_KEYS, "design space", required=("variables",))
        assembly = None
        if data.get("assembly") is not None:
            location = data.location_of("assembly")
            name = expect_string(data["assembly"], "assembly", location)
            assembly = resolve_path(name, document.path, kind="assembly", where=location)
        raw = expect_mapping(data["variables"], "variables", data.location_of("variables"))
        if not raw:
            raise SchemaError(
                "'variables' is empty", data.location_of("variables"), "declare at least one"
            )
        check_names(raw, "variables", data.location_of("variables"))
        catalogues: dict = {}
        variables = {
            str(name): _variable(name, value, raw, document.path, catalogues)
            for name, value in raw.items()
        }
        _refuse_shared_slots(variables)
        description = str(data.get("description", "")).strip()
        return cls(document.path, description, assembly, variables)

    @property
    def size(self) -> int:
        """The number of designs: the product of every variable's number of values."""
        return math.prod(len(variable.values) for variable in self.variables.values())

    def decode(self, codes: Mapping) -> dict[str, float]:
        """``{slot: SI value}`` of a design given as ``{variable: code}``.

        Parameters
        ----------
        codes:
            One code for every variable. A :class:`~acausal.model.yaml_source.LocatedMapping`
            (from a design file) puts the line of each code in the messages.

        Raises
        ------
        UnknownNameError
            For a variable the space does not declare.
        InputDataError
            For a missing code, or a code that is not an integer in range.
        """
        location_of = getattr(codes, "location_of", None)
        unknown = [name for name in codes if name not in self.variables]
        if unknown:
            raise UnknownNameError(
                f"no design variable {shown(unknown[0])} in {self.path}",
                location=location_of(unknown[0]) if location_of else None,
                hint=did_you_mean(str(unknown[0]), self.variables, "variables"),
            )
        missing = [name for name in self.variables if name not in codes]
        if missing:
            raise InputDataError(
                f"the design gives no code for {', '.join(missing)} of {self.path}",
                location=getattr(codes, "location", None),
                hint="give one code for every variable of the design space",
            )
        overrides = {}
        for name, variable in self.variables.items():
            overrides.update(
                variable.decode(codes[name], location_of(name) if location_of else None)
            )
        return overrides

    def check_slots(self, model) -> None:
        """Refuse a slot that is not a parameter of the compiled ``model``.

        Raises
        ------
        UnknownNameError
            Naming the variable, its slot, the model, and where the variable was declared.
        """
        known = model.parameter_names
        title = model.metadata["title"]
        for variable in self.variables.values():
            for slot in variable.slots:
                if slot not in known:
                    hint = did_you_mean(slot, known, "parameters")
                    if self.assembly is not None and str(self.assembly) != title:
                        hint = f"this design space is for {self.assembly}; {hint}"
                    raise UnknownNameError(
                        f"design variable '{variable.name}': slot '{slot}' is not a "
                        f"parameter of {title}",
                        location=variable.location,
                        hint=hint,
                    )


def _variable(name, value, variables, file: Path, catalogues: dict) -> DesignVariable:
    location = variables.location_of(name)
    what = f"variables.{name}"
    value = expect_mapping(value, what, location)
    check_keys(value, VARIABLE_KEYS, what, required=("values",))
    raw = expect_sequence(value["values"], f"{what}.values", value.location_of("values"))
    if not raw:
        raise SchemaError(f"'{what}.values' is empty", value.location_of("values"))
    description = str(value.get("description", ""))
    if ("slot" in value) == ("slots" in value):
        raise SchemaError(
            f"'{what}' needs either 'slot' (bare values in a 'unit') or 'slots' "
            "(catalogue entries), not both or neither",
            location,
            hint="e.g. slot: damper.rebound_valve.shim_thickness, unit: mm",
        )
    if "slots" in value:
        if "unit" in value:
            raise SchemaError(
                f"'{what}' chooses catalogue entries, whose catalogue declares the units",
                value.location_of("unit"),
                hint="remove 'unit'",
            )
        return _catalogue_variable(name, value, raw, what, description, location, file, catalogues)
    check_keys(value, VARIABLE_KEYS, what, required=("slot", "unit", "values"))
    where = value.location_of("slot")
    slot = check_name(
        expect_string(value["slot"], f"{what}.slot", where), f"{what}.slot", where, PATH
    )
    unit = expect_string(value["unit"], f"{what}.unit", value.location_of("unit"))
    values = tuple(
        expect_number(item, f"{what}.values[{index + 1}]", raw.location_of(index))
        for index, item in enumerate(raw)
    )
    settings = tuple(
        {slot: to_si(item, unit, f"design variable '{name}'", value.location_of("unit"))}
        for item in values
    )
    return DesignVariable(name, (slot,), unit, values, settings, description, location)


def _catalogue_variable(name, value, raw, what, description, location, file, catalogues):
    """A variable whose values are catalogue entries, each setting every slot of ``slots``."""
    where = value.location_of("slots")
    slots = check_names(
        expect_mapping(value["slots"], f"{what}.slots", where), f"{what}.slots", where, PATH
    )
    if not slots:
        raise SchemaError(f"'{what}.slots' is empty", value.location_of("slots"))
    names, settings = [], []
    for index, item in enumerate(raw):
        where = raw.location_of(index)
        item = expect_mapping(item, f"{what}.values[{index + 1}]", where)
        check_keys(item, ("catalogue",), f"{what}.values[{index + 1}]", required=("catalogue",))
        entry = load_entry(item["catalogue"], file, item.location_of("catalogue"), catalogues)
        setting = {}
        for slot, property_name in slots.items():
            if property_name not in entry.properties:
                raise UnknownNameError(
                    f"design variable '{name}': entry '{entry.name}' of {entry.catalogue} has "
                    f"no property '{property_name}' for the slot '{slot}'",
                    where,
                    hint=did_you_mean(str(property_name), entry.properties, "properties"),
                )
            if isinstance(entry.properties[property_name], str):
                raise InputDataError(
                    f"design variable '{name}': property '{property_name}' of entry "
                    f"'{entry.name}' is text ({entry.properties[property_name]!r}), not a number",
                    where,
                    hint="map slots to numeric properties only",
                )
            setting[str(slot)] = entry.properties[property_name]
        names.append(entry.name)
        settings.append(setting)
    return DesignVariable(
        name,
        tuple(str(slot) for slot in slots),
        "entry",
        tuple(names),
        tuple(settings),
        description,
        location,
    )


def _refuse_shared_slots(variables: dict[str, DesignVariable]) -> None:
    """Two variables on one slot would make one of them silently inert."""
    owner: dict[str, str] = {}
    for variable in variables.values():
        for slot in variable.slots:
            if slot in owner:
                raise SchemaError(
                    f"variables '{owner[slot]}' and '{variable.name}' both set '{slot}'",
                    variable.location,
                    hint="give each slot to one variable",
                )
            owner[slot] = variable.name


def load_design(design, base_directory=None, *, model=None) -> dict[str, float]:
    """Decode a design into parameter overrides ``{slot: SI value}``.

    Parameters
    ----------
    design:
        A design mapping ``{design_space: PATH, codes: {variable: code, ...}}``,
        or the path of a YAML file holding one.
    base_directory:
        The folder a relative path in ``design`` (the design file, or the design
        space of a mapping) is looked for first; default: the design file's folder
        for a file or a mapping read from one, else only the working directory and
        the installed folders.
    model:
        A compiled model; when given, every slot must be one of its parameters.

    Returns
    -------
    dict
        ``{parameter path: value in SI}``, ready for ``parameters=``.

    Raises
    ------
    AcausalError
        For a missing file, malformed YAML, a wrong shape, an unknown variable or
        unit, a missing or invalid code, or (with ``model``) a slot that is not a
        parameter; the message names the file, the line and the variable.
    """
    referring = _referring_file(design, base_directory)
    if isinstance(design, (str, os.PathLike)):
        where = Location(file=str(design))
        document = load_yaml(resolve_path(design, referring, kind="catalogue", where=where))
        design, referring = document.data, document.path
    elif not isinstance(design, Mapping):
        raise InputDataError(
            f"a design must be a mapping or the path of a design file, not {describe_value(design)}",
            hint="pass {'design_space': 'catalogs/paper_table6.yaml', 'codes': {'x1': 4, ...}}",
        )
    check_keys(design, DESIGN_KEYS, "design", required=("design_space", "codes"))
    location_of = getattr(design, "location_of", lambda key: None)
    name = expect_string(design["design_space"], "design_space", location_of("design_space"))
    space_location = location_of("design_space") or Location(file=str(name))
    space = DesignSpace.load(resolve_path(name, referring, kind="catalogue", where=space_location))
    codes = expect_mapping(design["codes"], "codes", location_of("codes"))
    if model is not None:
        space.check_slots(model)
    return space.decode(codes)


def _referring_file(design, base_directory) -> Path | None:
    """The file whose folder relative paths in ``design`` are searched first."""
    if base_directory is not None:
        # resolve_path searches the folder of a referring *file*: name one inside it.
        return Path(base_directory) / "design.yaml"
    location = getattr(design, "location", None)
    return Path(location.file) if location is not None and location.file else None
