"""YAML assemblies: component instances, connections, sub-assemblies, inputs and outputs.

An assembly file reads::

    description: two masses pushed by a force
    components:
      m1:   {type: mass, parameters: {m: 1.0}, start: {flange.s: 0.0}}
      push: {type: force_source}
      inner: {type: assembly, file: damper.yaml, parameters: {orifice.area: 1.0e-6}}
      pend: {type: equations, parameters: {...}, variables: {...}, ports: {...}, equations: [...]}
    connections:
      - [m1.flange, push.flange]            # one node: the ports joined there
    inputs:
      force: {to: push.force, default: 0.0, unit: N}   # or just `force: push.force`
    outputs: {position: m1.flange.s}
    ports: {rod: m1.flange}                  # exposed, when used as a sub-assembly
    initial: steady_state                    # optional
    calibration: {m1.m: {min: 0.5, max: 2.0}}   # optional: ranges for `acausal calibrate`

Loading only parses and checks the shape of the YAML; it imports no component
and no sympy, so a warm start (model already compiled and cached) stays fast.
The flatten pass instantiates the components.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from acausal.errors import Location, SchemaError, shorten
from acausal.model.names import NAME, PATH, check_name, check_names
from acausal.model.paths import resolve_path
from acausal.model.schema import (
    check_keys,
    expect_mapping,
    expect_number,
    expect_sequence,
    expect_string,
)
from acausal.model.yaml_source import Document, load_yaml

TOP_LEVEL_KEYS = (
    "description",
    "components",
    "connections",
    "inputs",
    "outputs",
    "ports",
    "initial",
    "calibration",
    "notes",
)
COMPONENT_KEYS = (
    "type",
    "parameters",
    "start",
    "file",
    "variables",
    "ports",
    "equations",
    "description",
)
INITIAL_MODES = ("start_values", "steady_state")


@dataclass
class ComponentSpec:
    """One entry of ``components:``."""

    name: str
    type: str
    parameters: dict
    start: dict
    location: Location
    raw: Mapping
    assembly: Assembly | None = None  # for type: assembly


@dataclass
class InputSpec:
    """A signal the caller provides at run time, bound to a variable or signal port."""

    name: str
    target: str
    default: float
    unit: str
    location: Location


@dataclass
class Reference:
    """A dotted path written in the YAML, with where it was written."""

    path: str
    location: Location


@dataclass(frozen=True)
class CalibrationRange:
    """``calibration: {path: {min: ..., max: ...}}``: where a fit may move a parameter [SI].

    Distinct from a component's validity bounds, which it must lie within (checked
    when compiling, where the parameters are known). Only the compiled (top-level)
    assembly's block counts; a sub-assembly's is parsed and ignored.
    """

    minimum: float
    maximum: float
    location: Location


@dataclass
class Assembly:
    """A parsed assembly file (and, recursively, its sub-assemblies).

    The model layer only reads and checks it; :func:`acausal.load` returns the
    subclass :class:`acausal.Assembly`, whose ``compile()`` and ``check()`` reach
    the compiler.
    """

    document: Document
    description: str
    components: dict[str, ComponentSpec]
    connections: list[list[Reference]]
    inputs: dict[str, InputSpec]
    outputs: dict[str, Reference]
    ports: dict[str, Reference]
    initial: str
    calibration: dict[str, CalibrationRange] = field(default_factory=dict)

    @property
    def path(self) -> Path:
        return self.document.path

    def documents(self) -> list[Document]:
        """This file and every sub-assembly file, each once, in a fixed order."""
        seen: dict[Path, Document] = {self.document.path: self.document}
        for spec in self.components.values():
            if spec.assembly is not None:
                for document in spec.assembly.documents():
                    seen.setdefault(document.path, document)
        return list(seen.values())

    def component_types(self) -> set[str]:
        """Registered type names used here or in any sub-assembly."""
        types = set()
        for spec in self.components.values():
            if spec.assembly is not None:
                types |= spec.assembly.component_types()
            elif spec.type != "equations":
                types.add(spec.type)
        return types

    def text_hash(self) -> str:
        """Hash of the text of every YAML file involved (part of the compile cache key)."""
        digest = hashlib.sha256()
        for document in self.documents():
            digest.update(str(document.path.name).encode())
            digest.update(document.text.encode())
        return digest.hexdigest()


def load(path: str | Path) -> Assembly:
    """Read an assembly file; relative paths resolve as the package documents."""
    where = Location(file=str(path))  # a missing file is named as the place of the error
    return _load(resolve_path(str(path), None, kind="assembly", where=where), stack=())


def _load(path: Path, stack: tuple[Path, ...]) -> Assembly:
    document = load_yaml(path)
    data = document.data
    check_keys(data, TOP_LEVEL_KEYS, "assembly")
    components_raw = expect_mapping(
        data.get("components"), "components", _where(data, "components", document)
    )
    components = {
        name: _component(name, value, document, stack + (path,))
        for name, value in components_raw.items()
    }
    connections = _connections(data, document)
    inputs = _inputs(data, document)
    outputs = _references(data, "outputs", document)
    ports = _references(data, "ports", document)
    initial = data.get("initial", "start_values")
    if initial not in INITIAL_MODES:
        raise SchemaError(
            f"initial: '{shorten(initial)}' is not one of {', '.join(INITIAL_MODES)}",
            _where(data, "initial", document),
        )
    description = data.get("description", "")
    return Assembly(
        document,
        str(description),
        components,
        connections,
        inputs,
        outputs,
        ports,
        initial,
        _calibration(data, document),
    )


def _where(mapping, key, document: Document) -> Location:
    if hasattr(mapping, "location_of") and key in mapping:
        return mapping.location_of(key)
    return getattr(mapping, "location", Location(file=str(document.path)))


def _component(name: str, value, document: Document, stack: tuple[Path, ...]) -> ComponentSpec:
    # Checked before the name goes into any message or location.
    check_name(name, "components", _where(document.data["components"], name, document))
    location = _where(document.data["components"], name, document).with_component(name)
    value = expect_mapping(value, f"component '{name}'", location)
    check_keys(value, COMPONENT_KEYS, f"component '{name}'")
    type_name = check_name(
        expect_string(value.get("type"), f"type of component '{name}'", location),
        f"type of component '{name}'",
        location,
    )
    parameters = dict(
        expect_mapping(value.get("parameters") or {}, f"parameters of '{name}'", location)
    )
    start = dict(expect_mapping(value.get("start") or {}, f"start values of '{name}'", location))
    for what, key in (("parameters", "parameters"), ("start values", "start")):
        check_names(value.get(key) or {}, f"{what} of '{name}'", location, PATH)
    spec = ComponentSpec(name, type_name, parameters, start, location, value)
    if type_name == "assembly":
        file_name = expect_string(value.get("file"), f"file of sub-assembly '{name}'", location)
        inner_path = resolve_path(file_name, document.path, kind="assembly", where=location)
        if inner_path in stack or inner_path == document.path:
            raise SchemaError(
                f"sub-assembly '{name}' includes {inner_path.name}, which includes itself",
                location,
                hint="an assembly cannot contain itself, directly or through others",
            )
        spec.assembly = _load(inner_path, stack)
    return spec


def _connections(data, document: Document) -> list[list[Reference]]:
    raw = data.get("connections") or []
    where = _where(data, "connections", document)
    nodes = []
    for index, node in enumerate(expect_sequence(raw, "connections", where)):
        node_location = raw.location_of(index) if hasattr(raw, "location_of") else where
        node = expect_sequence(node, f"connection {index + 1}", node_location)
        if len(node) < 2:
            raise SchemaError(
                f"connection {index + 1} joins {len(node)} port(s); a node needs at least two",
                node_location,
                hint="write the ports joined at one node as a list: [a.port, b.port]",
            )
        what = f"port in connection {index + 1}"
        nodes.append(
            [
                Reference(
                    check_name(expect_string(p, what, node_location), what, node_location, PATH),
                    node_location,
                )
                for p in node
            ]
        )
    return nodes


def _inputs(data, document: Document) -> dict[str, InputSpec]:
    raw = data.get("inputs") or {}
    where = _where(data, "inputs", document)
    inputs = {}
    for name, value in check_names(expect_mapping(raw, "inputs", where), "inputs", where).items():
        location = _where(raw, name, document)
        if isinstance(value, str):
            value = {"to": value}
        value = expect_mapping(value, f"input '{name}'", location)
        check_keys(value, ("to", "default", "unit", "description"), f"input '{name}'")
        what = f"'to' of input '{name}'"
        target = check_name(expect_string(value.get("to"), what, location), what, location, PATH)
        try:
            default = float(value.get("default", 0.0))
        except (TypeError, ValueError):
            raise SchemaError(f"default of input '{name}' must be a number", location) from None
        inputs[name] = InputSpec(name, target, default, str(value.get("unit", "1")), location)
    return inputs


def _calibration(data, document: Document) -> dict[str, CalibrationRange]:
    raw = data.get("calibration") or {}
    ranges = {}
    for path, value in expect_mapping(
        raw, "calibration", _where(data, "calibration", document)
    ).items():
        location = _where(raw, path, document)
        path = check_name(path, "calibration", location, PATH)
        value = expect_mapping(value, f"calibration.{path}", location)
        check_keys(value, (), f"calibration.{path}", required=("min", "max"))
        low = expect_number(value["min"], f"calibration.{path}.min", location)
        high = expect_number(value["max"], f"calibration.{path}.max", location)
        if not low < high:
            raise SchemaError(
                f"calibration range of '{path}': min {low:g} must be below max {high:g}",
                location,
                hint="write {min: lower, max: upper} in SI units",
            )
        ranges[path] = CalibrationRange(low, high, location)
    return ranges


def _references(data, key: str, document: Document) -> dict[str, Reference]:
    """``outputs:`` or ``ports:``: names, each bound to a dotted path."""
    raw = data.get(key) or {}
    where = _where(data, key, document)
    references = {}
    for name, value in check_names(expect_mapping(raw, key, where), key, where, NAME).items():
        location = _where(raw, name, document)
        what = f"{key} '{name}'"
        path = check_name(expect_string(value, what, location), what, location, PATH)
        references[name] = Reference(path, location)
    return references
