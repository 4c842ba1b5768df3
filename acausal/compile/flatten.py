"""Flatten: an Assembly becomes one system of equations over named unknowns.

Every component instance contributes its equations and variables under its
full dotted path; each connection node adds "across variables equal" and
"through variables sum to zero"; sub-assemblies are flattened in place under
their own prefix. Each equation and variable remembers where it came from (file,
YAML line, component, port) so that later passes can name the culprit of an
unbalanced or singular system in the user's terms.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy

from acausal.compile.differentiate import Derivatives, expand_der
from acausal.errors import (
    DomainMismatchError,
    Location,
    SchemaError,
    UnconnectedPortError,
    UnknownNameError,
    did_you_mean,
)
from acausal.model.assembly import Assembly, ComponentSpec
from acausal.model.component import (
    DerivedInstance,
    ParameterInstance,
    PortInstance,
    VariableInstance,
)
from acausal.model.domains import SIGNAL
from acausal.model.registry import load_component_class
from acausal.model.text_component import text_component_class


@dataclass
class FlatEquation:
    """A residual (= 0) with a description of its origin."""

    residual: sympy.Expr
    origin: str
    location: Location
    written: sympy.Expr | None = None  # as the component wrote it, before alias substitution


@dataclass
class InputSignal:
    """A signal given at run time (sampled data or a constant default)."""

    name: str
    symbol: sympy.Symbol
    default: float
    unit: str


@dataclass
class FlatSystem:
    """The flattened model: equations over unknowns, with parameters and inputs."""

    equations: list[FlatEquation]
    variables: dict[sympy.Symbol, VariableInstance]
    parameters: dict[sympy.Symbol, ParameterInstance]
    derived: list[DerivedInstance]
    inputs: dict[str, InputSignal]
    outputs: dict[str, sympy.Symbol]
    derivatives: Derivatives
    initial: str
    exposed_ports: list[str] = field(default_factory=list)
    by_path: dict[str, sympy.Symbol] = field(default_factory=dict)

    @property
    def constants(self) -> set[sympy.Symbol]:
        """Symbols with zero time derivative: parameters and derived parameters."""
        return set(self.parameters) | {d.symbol for d in self.derived}


class _Collector:
    """Accumulates the content of every component instance during flattening."""

    def __init__(self):
        self.equations: list[FlatEquation] = []
        self.variables: dict[sympy.Symbol, VariableInstance] = {}
        self.parameters: dict[sympy.Symbol, ParameterInstance] = {}
        self.derived: list[DerivedInstance] = []
        self.ports: dict[str, PortInstance] = {}
        self.port_locations: dict[str, Location] = {}
        self.port_aliases: dict[str, str] = {}  # exposed port of a sub-assembly -> real port
        self.by_path: dict[str, sympy.Symbol] = {}
        self.connected: set[str] = set()
        self.node_groups: list[tuple[list[str], Location]] = []  # ports joined at each node
        self.node_of: dict[str, int] = {}

    def add_variable(self, variable: VariableInstance) -> None:
        self.variables[variable.symbol] = variable
        self.by_path[variable.path] = variable.symbol

    def resolve_port(self, path: str) -> str:
        while path in self.port_aliases:
            path = self.port_aliases[path]
        return path


def flatten(assembly: Assembly, close_exposed_ports: bool = False) -> FlatSystem:
    """Flatten ``assembly`` (see the module docstring).

    Parameters
    ----------
    close_exposed_ports:
        Treat the assembly's own exposed ports as free ends (through variables
        zero) so that a sub-assembly can be checked on its own.
    """
    collector = _Collector()
    _instantiate(assembly, "", {}, collector)
    exposed = [_join("", name) for name in assembly.ports]
    for name, reference in assembly.ports.items():
        collector.port_aliases[name] = _port_path(collector, reference.path, reference.location)

    _connect(assembly, "", collector)
    _emit_nodes(collector)

    # Inputs first: a signal port that an input drives is connected (to the input).
    inputs = {}
    for name, spec in assembly.inputs.items():
        symbol = sympy.Symbol(f"input:{name}", real=True)
        target = _input_target(collector, spec.target, spec.location)
        collector.equations.append(
            FlatEquation(target - symbol, f"input '{name}' drives {spec.target}", spec.location)
        )
        inputs[name] = InputSignal(name, symbol, spec.default, spec.unit)
    _close_unconnected(
        collector,
        collector.connected,
        exposed_free=close_exposed_ports,
        exposed=set(assembly.ports),
    )

    outputs = {
        name: _value_symbol(collector, reference.path, reference.location)
        for name, reference in assembly.outputs.items()
    }

    derivatives = Derivatives()
    constants = set(collector.parameters) | {d.symbol for d in collector.derived}
    for equation in collector.equations:
        equation.residual = expand_der(equation.residual, derivatives, constants)

    return FlatSystem(
        equations=collector.equations,
        variables=collector.variables,
        parameters=collector.parameters,
        derived=collector.derived,
        inputs=inputs,
        outputs=outputs,
        derivatives=derivatives,
        initial=assembly.initial,
        exposed_ports=exposed,
        by_path=collector.by_path,
    )


def _join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


def _instantiate(assembly: Assembly, prefix: str, overrides: dict, collector: _Collector) -> None:
    """Create every component of ``assembly`` under ``prefix``; ``overrides`` are relative paths."""
    for spec in assembly.components.values():
        path = _join(prefix, spec.name)
        own = {
            k[len(spec.name) + 1 :]: v
            for k, v in overrides.items()
            if k.startswith(spec.name + ".")
        }
        if spec.assembly is not None:
            _instantiate_subassembly(spec, path, {**spec.parameters, **own}, collector)
            continue
        cls = (
            text_component_class(spec)
            if spec.type == "equations"
            else load_component_class(spec.type, spec.location)
        )
        parameters = {**spec.parameters, **own}
        instance = cls(
            path,
            parameters=parameters,
            start=spec.start,
            location=spec.location.with_component(path),
        )
        content = instance.content()
        for variable in content.variables:
            collector.add_variable(variable)
        for parameter in content.parameters:
            collector.parameters[parameter.symbol] = parameter
            collector.by_path[parameter.path] = parameter.symbol
        for derived in content.derived:
            collector.derived.append(derived)
            collector.by_path[derived.path] = derived.symbol
        for port in content.ports:
            collector.ports[port.path] = port
            collector.port_locations[port.path] = spec.location.with_component(path, port.name)
        for index, residual in enumerate(content.equations):
            collector.equations.append(
                FlatEquation(
                    residual,
                    f"{path} ({spec.type}) equation {index + 1}",
                    spec.location.with_component(path),
                )
            )


def _instantiate_subassembly(
    spec: ComponentSpec, path: str, overrides: dict, collector: _Collector
) -> None:
    inner = spec.assembly
    unknown_heads = sorted({k.split(".")[0] for k in overrides} - set(inner.components))
    if unknown_heads:
        raise UnknownNameError(
            f"sub-assembly '{path}' ({inner.path.name}) has no component '{unknown_heads[0]}' to set parameters of",
            spec.location,
            hint=did_you_mean(unknown_heads[0], inner.components, "components"),
        )
    _instantiate(inner, path, overrides, collector)
    _connect(inner, path, collector)
    for name, reference in inner.ports.items():
        collector.port_aliases[_join(path, name)] = _port_path(
            collector, _join(path, reference.path), reference.location
        )
    # The inner assembly's inputs become signal input ports of the sub-assembly.
    for name, input_spec in inner.inputs.items():
        port_path = _join(path, name)
        symbol = sympy.Symbol(f"{port_path}.u", real=True)
        port = PortInstance(
            name, port_path, SIGNAL, optional=False, direction="input", symbols={"u": symbol}
        )
        collector.ports[port_path] = port
        collector.port_locations[port_path] = spec.location.with_component(path, name)
        collector.add_variable(
            VariableInstance(symbol, f"{port_path}.u", input_spec.unit, None, False, None, "", path)
        )
        target = _input_target(collector, _join(path, input_spec.target), input_spec.location)
        collector.equations.append(
            FlatEquation(
                target - symbol, f"input '{name}' of sub-assembly '{path}'", input_spec.location
            )
        )


def _port_path(collector: _Collector, path: str, location: Location) -> str:
    resolved = collector.resolve_port(path)
    if resolved not in collector.ports:
        raise UnknownNameError(
            f"'{path}' is not a port",
            location,
            hint=did_you_mean(path, collector.ports, "ports"),
        )
    return resolved


def _value_symbol(collector: _Collector, path: str, location: Location) -> sympy.Symbol:
    """The symbol a dotted path names: a variable, or the value of a signal port."""
    if path in collector.by_path:
        return collector.by_path[path]
    port_path = collector.resolve_port(path)
    port = collector.ports.get(port_path)
    if port is not None and port.domain is SIGNAL:
        return port.symbols["u"]
    raise UnknownNameError(
        f"'{path}' names no variable or signal port",
        location,
        hint=did_you_mean(path, list(collector.by_path) + list(collector.ports), "names"),
    )


def _input_target(collector: _Collector, path: str, location: Location) -> sympy.Symbol:
    """The symbol an input drives; a signal port it drives counts as connected."""
    symbol = _value_symbol(collector, path, location)
    port_path = collector.resolve_port(path)
    if port_path in collector.ports:
        collector.connected.add(port_path)
    return symbol


def _connect(assembly: Assembly, prefix: str, collector: _Collector) -> None:
    """Record the nodes of ``assembly``'s connections (equations come once all are known).

    Connections that share a port are one node, as with Modelica's pairwise
    ``connect``: ``[a, b]`` and ``[b, c]`` join a, b and c; so is a sub-assembly's
    internal node and the parent's node at its exposed port.
    """
    groups, group_of = collector.node_groups, collector.node_of
    for node in assembly.connections:
        location = node[0].location
        paths = [_port_path(collector, _join(prefix, ref.path), ref.location) for ref in node]
        if len(set(paths)) != len(paths):
            raise SchemaError(
                f"a port appears twice in the connection [{', '.join(r.path for r in node)}]",
                location,
            )
        joined = sorted({group_of[p] for p in paths if p in group_of})
        if joined:
            target = joined[0]
            for other in joined[1:]:
                groups[target][0].extend(groups[other][0])
                for p in groups[other][0]:
                    group_of[p] = target
                groups[other] = ([], location)
        else:
            target = len(groups)
            groups.append(([], location))
        for p in paths:
            if p not in group_of:
                groups[target][0].append(p)
                group_of[p] = target
    collector.connected.update(group_of)


def _emit_nodes(collector: _Collector) -> None:
    for paths, location in collector.node_groups:
        if paths:
            _node_equations(collector, paths, location)


def _node_equations(collector: _Collector, paths: list[str], location: Location) -> None:
    """Across variables equal, through variables summing to zero, at one node."""
    ports = [collector.ports[p] for p in paths]
    first = ports[0]
    for port in ports[1:]:
        if port.domain is not first.domain:
            raise DomainMismatchError(
                f"connection joins '{first.path}' ({first.domain.name}) with '{port.path}' ({port.domain.name})",
                location,
                hint="only ports of the same domain can be connected",
            )
    described = "[" + ", ".join(paths) + "]"
    if first.domain is SIGNAL:
        drivers = [p.path for p in ports if p.direction == "output"]
        if len(drivers) > 1:
            raise DomainMismatchError(
                f"signal node {described} is driven by {len(drivers)} outputs ({', '.join(drivers)})",
                location,
                hint="a signal node needs exactly one output",
            )
    for quantity in first.domain.across:
        for port in ports[1:]:
            collector.equations.append(
                FlatEquation(
                    port.symbols[quantity.name] - first.symbols[quantity.name],
                    f"connection {described}: {quantity.name} equal",
                    location,
                )
            )
    for quantity in first.domain.through:
        collector.equations.append(
            FlatEquation(
                sympy.Add(*[p.symbols[quantity.name] for p in ports]),
                f"connection {described}: {quantity.name} sums to zero",
                location,
            )
        )


def _close_unconnected(
    collector: _Collector, connected: set[str], exposed_free: bool, exposed: set[str]
) -> None:
    exposed_targets = {collector.resolve_port(name) for name in exposed}
    for path, port in collector.ports.items():
        if path in connected:
            continue
        location = collector.port_locations[path]
        if port.domain is SIGNAL and port.direction == "output":
            continue  # an output may go unused
        if port.optional or (exposed_free and path in exposed_targets):
            for quantity in port.domain.through:
                collector.equations.append(
                    FlatEquation(
                        port.symbols[quantity.name], f"unconnected port {path}: free end", location
                    )
                )
            continue
        if path in exposed_targets:
            continue  # an exposed port of an assembly being checked as a part
        raise UnconnectedPortError(
            f"port '{port.name}' ({port.domain.name}) is not connected",
            location,
            hint="connect it under connections:, or expose it under ports: if this assembly is a part",
        )
