"""The generic component type ``equations``: a component written entirely in YAML.

::

    pendulum:
      type: equations
      parameters: {L: 1.0, g: 9.81, m: 1.0}
      variables: {x: 0.6, y: -0.8, vx: 0.0, vy: 0.0, T: 0.0}   # or x: {start: 0.6, fixed: true}
      ports: {flange: translational}                          # referenced as flange.s, flange.f
      equations:
        - der(x) = vx
        - x**2 + y**2 = L**2

Equations are parsed with a whitelist of names (see
:mod:`acausal.model.text_equations`), never evaluated as Python.
"""

from __future__ import annotations

from collections.abc import Mapping

from acausal.errors import Location, SchemaError, did_you_mean
from acausal.model.component import Component, Parameter, Port, Variable
from acausal.model.domains import DOMAINS, SIGNAL
from acausal.model.names import check_names, shown
from acausal.model.schema import check_keys, expect_mapping, expect_sequence, expect_string
from acausal.model.text_equations import parse_equation


def text_component_class(spec) -> type[Component]:
    """Build a Component subclass from a ``type: equations`` entry (a ComponentSpec)."""
    raw, location = spec.raw, spec.location
    check_keys(
        raw,
        ("type", "parameters", "variables", "ports", "equations", "description"),
        f"component '{spec.name}'",
    )

    parameters = {}
    for name, value in _names(raw, "parameters", spec.name, location).items():
        try:
            parameters[str(name)] = Parameter(float(value))
        except (TypeError, ValueError):
            raise SchemaError(
                f"parameter '{name}' of '{spec.name}' must be a number, got {shown(value)}",
                location,
            ) from None

    variables = {}
    for name, value in _names(raw, "variables", spec.name, location).items():
        variables[str(name)] = _variable(spec.name, str(name), value, location)

    ports = {}
    for name, value in _names(raw, "ports", spec.name, location).items():
        ports[str(name)] = _port(spec.name, str(name), value, location)

    clash = set(parameters) & set(variables) | (set(parameters) | set(variables)) & set(ports)
    if clash:
        raise SchemaError(
            f"'{sorted(clash)[0]}' is declared twice in component '{spec.name}'", location
        )

    texts = expect_sequence(raw.get("equations") or [], f"equations of '{spec.name}'", location)
    equation_locations = [
        texts.location_of(i).with_component(spec.name)
        if hasattr(texts, "location_of")
        else location
        for i in range(len(texts))
    ]
    texts = [
        expect_string(t, f"equation of '{spec.name}'", loc)
        for t, loc in zip(texts, equation_locations, strict=False)
    ]

    class TextComponent(Component):
        __doc__ = str(raw.get("description") or f"Equations of '{spec.name}', written in YAML.")

        @classmethod
        def declared_ports(cls):
            return ports

        @classmethod
        def declared_parameters(cls):
            return parameters

        @classmethod
        def declared_variables(cls):
            return variables

        def equations(self):
            names = {name: getattr(self, name) for name in (*parameters, *variables)}
            for port_name in ports:
                port = getattr(self, port_name)
                names.update({f"{port_name}.{q}": symbol for q, symbol in port.symbols.items()})
            return [
                parse_equation(text, names, where)
                for text, where in zip(texts, equation_locations, strict=False)
            ]

    TextComponent.__name__ = TextComponent.__qualname__ = f"Equations[{spec.name}]"
    return TextComponent


def _names(raw, key: str, component: str, location: Location):
    """The mapping under ``key``, every name in it checked (they become symbols and messages)."""
    what = f"{key} of '{component}'"
    return check_names(expect_mapping(raw.get(key) or {}, what, location), what, location)


def _variable(component: str, name: str, value, location: Location) -> Variable:
    if value is None or isinstance(value, (int, float)) and not isinstance(value, bool):
        return Variable(start=value)
    if isinstance(value, Mapping):
        check_keys(
            value,
            ("start", "fixed", "unit", "nominal", "description"),
            f"variable '{name}' of '{component}'",
        )
        return Variable(
            start=value.get("start"),
            fixed=bool(value.get("fixed", False)),
            unit=str(value.get("unit", "1")),
            nominal=value.get("nominal"),
            description=str(value.get("description", "")),
        )
    raise SchemaError(
        f"variable '{name}' of '{component}' needs a start value or {{start: ..., fixed: ...}}, got {shown(value)}",
        location,
    )


def _port(component: str, name: str, value, location: Location) -> Port:
    if isinstance(value, str):
        value = {"domain": value}
    value = expect_mapping(value, f"port '{name}' of '{component}'", location)
    domain_name = str(value.get("domain"))
    if domain_name not in DOMAINS:
        raise SchemaError(
            f"port '{name}' of '{component}' has unknown domain {shown(domain_name)}",
            location.with_component(component, name),
            hint=did_you_mean(domain_name, DOMAINS, "domains"),
        )
    domain = DOMAINS[domain_name]
    direction = value.get("direction")
    if domain is SIGNAL and direction not in ("input", "output"):
        raise SchemaError(
            f"signal port '{name}' of '{component}' needs direction: input or output",
            location.with_component(component, name),
        )
    return Port(domain, optional=bool(value.get("optional", False)), direction=direction)
