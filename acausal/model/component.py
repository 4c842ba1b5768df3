"""What a user declares: components with ports, parameters, variables and equations.

A component is a Python class. Its class attributes declare

* ports (:class:`Port`, of a domain from :mod:`acausal.model.domains`),
* parameters (:class:`Parameter`: default, unit, bounds, description),
* derived parameters (:class:`DerivedParameter`: an expression of parameters, or
  a registered Python helper such as a small linear solve; evaluated once per
  simulation before integration, never baked into generated code),
* variables (:class:`Variable`: start value, unit, nominal magnitude),

and its :meth:`Component.equations` method returns sympy equations in terms of
them. Inside ``equations`` every declaration reads as a sympy symbol named by its
full dotted instance path (``self.area`` is ``damper.orifice.area``, ``self.a.p``
is ``damper.orifice.a.p``), and ``der(x)`` from :mod:`acausal.model.symbols` is
the time derivative.

Example
-------
>>> class Mass(Component):
...     '''Point mass: m * der(v) = f, der(s) = v.'''
...     flange = Port(TRANSLATIONAL)
...     m = Parameter(1.0, unit="kg", bounds=(0.0, None))
...     v = Variable(start=0.0, unit="m/s")
...     def equations(self):
...         return [der(self.flange.s) - self.v, self.m * der(self.v) - self.flange.f]
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field

import sympy

from acausal.errors import (
    InputDataError,
    Location,
    UnknownParameterError,
    did_you_mean,
    shorten,
)
from acausal.model.bounds import checked_value
from acausal.model.domains import SIGNAL, Domain
from acausal.model.names import PATH, is_name

Number = float


def _real_symbol(name: str) -> sympy.Symbol:
    return sympy.Symbol(name, real=True)


class Declaration:
    """Base of class-attribute declarations; remembers its attribute name."""

    name: str = ""
    description: str = ""

    def __set_name__(self, owner, name):
        self.name = name


class Parameter(Declaration):
    """A value fixed during a simulation, changeable between simulations without recompiling.

    Parameters
    ----------
    default:
        Default value in SI units.
    unit:
        SI unit, for documentation and listings (``"m^2"``, ``"Pa"``, ``"1"``).
    bounds:
        ``(lower, upper)`` validity bounds, ``None`` for unbounded; checked
        whenever a value is set.
    description:
        One line for listings and error messages.
    """

    def __init__(
        self,
        default: Number,
        unit: str = "1",
        bounds: tuple[Number | None, Number | None] = (None, None),
        description: str = "",
    ):
        self.default = float(default)
        self.unit = unit
        self.bounds = bounds
        self.description = description

    def check(self, value: float, path: str, location: Location | None = None) -> float:
        """Return ``value`` as a float, or raise if it is not finite or out of bounds."""
        return checked_value(path, value, self.unit, self.bounds, location)


class DerivedParameter(Declaration):
    """A parameter computed from other parameters once per simulation.

    Give either ``expression``, a function of the component instance returning a
    sympy expression in its parameters, or ``function`` with ``arguments``: a
    plain Python function of floats (for example a plate-theory solve) called
    with the named parameters' values. The compiler writes the evaluation into
    the generated module's ``derived_parameters``, so the right-hand side reads
    the result from the parameter array and a design change never recompiles.
    """

    def __init__(
        self,
        expression: Callable[[Component], sympy.Expr] | None = None,
        *,
        function: Callable[..., float] | None = None,
        arguments: Iterable[str] = (),
        unit: str = "1",
        description: str = "",
    ):
        if (expression is None) == (function is None):
            raise TypeError("DerivedParameter needs exactly one of expression= or function=")
        # The generated module imports the function by these names.
        if function is not None and not is_name(
            f"{function.__module__}.{function.__qualname__}", PATH
        ):
            raise TypeError("DerivedParameter function= must be importable by its module and name")
        self.expression = expression
        self.function = function
        self.arguments = tuple(arguments)
        self.unit = unit
        self.description = description


class Variable(Declaration):
    """A time-varying unknown of the component.

    Parameters
    ----------
    start:
        Start value: the initial condition if the compiler selects the variable
        as a state, otherwise a guess for the initialisation's Newton solve.
    unit, description:
        For listings.
    nominal:
        Typical magnitude; sets the state's absolute tolerance (rtol * nominal)
        and scales pivoting in state selection. Defaults to ``|start|`` or 1.
    fixed:
        Force ``start`` as an initial condition even if the variable is not a state.
    """

    def __init__(
        self,
        start: Number | None = None,
        unit: str = "1",
        nominal: Number | None = None,
        fixed: bool = False,
        description: str = "",
    ):
        self.start = None if start is None else float(start)
        self.unit = unit
        self.nominal = nominal
        self.fixed = fixed
        self.description = description


class Port(Declaration):
    """A connection point of a domain.

    Parameters
    ----------
    domain:
        The connector type.
    optional:
        If true, the port may stay unconnected; its through variables are then
        zero (a free end, as in Modelica).
    direction:
        For signal ports: ``"input"`` or ``"output"``.
    """

    def __init__(
        self,
        domain: Domain,
        optional: bool = False,
        direction: str | None = None,
        description: str = "",
    ):
        if domain is SIGNAL and direction not in ("input", "output"):
            raise TypeError("a signal port needs direction='input' or 'output'")
        self.domain = domain
        self.optional = optional
        self.direction = direction
        self.description = description


@dataclass
class PortInstance:
    """A port of a component instance: its symbols, one per connector quantity."""

    name: str
    path: str
    domain: Domain
    optional: bool
    direction: str | None
    symbols: dict[str, sympy.Symbol]

    def __getattr__(self, quantity: str) -> sympy.Symbol:
        try:
            return self.__dict__["symbols"][quantity]
        except KeyError:
            raise AttributeError(
                f"port '{self.__dict__.get('path')}' of domain "
                f"'{self.__dict__['domain'].name}' has no variable '{quantity}'"
            ) from None


@dataclass
class VariableInstance:
    """A variable of the flattened model with its declaration data."""

    symbol: sympy.Symbol
    path: str
    unit: str
    start: float | None
    fixed: bool
    nominal: float | None
    description: str
    component: str


@dataclass
class ParameterInstance:
    symbol: sympy.Symbol
    path: str
    value: float
    declaration: Parameter
    component: str


@dataclass
class DerivedInstance:
    symbol: sympy.Symbol
    path: str
    declaration: DerivedParameter
    expression: sympy.Expr | None
    arguments: tuple[sympy.Symbol, ...]
    component: str


@dataclass
class ComponentContent:
    """Everything a component instance contributes to the flat system."""

    ports: list[PortInstance] = field(default_factory=list)
    parameters: list[ParameterInstance] = field(default_factory=list)
    derived: list[DerivedInstance] = field(default_factory=list)
    variables: list[VariableInstance] = field(default_factory=list)
    equations: list[sympy.Expr] = field(default_factory=list)


class Component:
    """Base class of every component; see the module docstring.

    Subclasses are registered through the ``acausal.components`` entry point
    group, so the compiler finds them by the name used in YAML ``type:``.
    """

    _ports: dict[str, Port]
    _parameters: dict[str, Parameter]
    _derived: dict[str, DerivedParameter]
    _variables: dict[str, Variable]

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        cls._ports, cls._parameters, cls._derived, cls._variables = {}, {}, {}, {}
        for klass in reversed(cls.__mro__):
            for name, value in vars(klass).items():
                if isinstance(value, Declaration) and not is_name(name):
                    # A name given with setattr may be any text; it becomes symbols and messages.
                    raise TypeError(f"{cls.__name__} declares {name!r}, which is not a name")
                if isinstance(value, Port):
                    cls._ports[name] = value
                elif isinstance(value, Parameter):
                    cls._parameters[name] = value
                elif isinstance(value, DerivedParameter):
                    cls._derived[name] = value
                elif isinstance(value, Variable):
                    cls._variables[name] = value

    def __init__(
        self,
        path: str,
        parameters: Mapping[str, float] | None = None,
        start: Mapping[str, float | Mapping] | None = None,
        location: Location | None = None,
    ):
        self.path = path
        self.location = location or Location(component=path)
        self._symbols: dict[str, object] = {}
        for name, port in self.declared_ports().items():
            self._symbols[name] = PortInstance(
                name=name,
                path=self._join(name),
                domain=port.domain,
                optional=port.optional,
                direction=port.direction,
                symbols={
                    q.name: _real_symbol(self._join(name, q.name)) for q in port.domain.quantities
                },
            )
        for name in (
            *self.declared_parameters(),
            *self.declared_derived(),
            *self.declared_variables(),
        ):
            self._symbols[name] = _real_symbol(self._join(name))
        self._values = self._resolve_parameters(dict(parameters or {}))
        self._starts = self._resolve_starts(dict(start or {}))

    # -- declarations (class level; overridden by data-defined components) --------------
    @classmethod
    def declared_ports(cls) -> dict[str, Port]:
        return cls._ports

    @classmethod
    def declared_parameters(cls) -> dict[str, Parameter]:
        return cls._parameters

    @classmethod
    def declared_derived(cls) -> dict[str, DerivedParameter]:
        return cls._derived

    @classmethod
    def declared_variables(cls) -> dict[str, Variable]:
        return cls._variables

    def equations(self) -> list:
        """The component's equations: sympy ``Eq`` objects or residual expressions (= 0)."""
        raise NotImplementedError(f"{type(self).__name__} declares no equations")

    # -- instance symbols ---------------------------------------------------------------
    def __getattribute__(self, name):
        symbols = object.__getattribute__(self, "__dict__").get("_symbols")
        if symbols is not None and name in symbols:
            return symbols[name]
        return object.__getattribute__(self, name)

    def _join(self, *names: str) -> str:
        return ".".join((self.path, *names)) if self.path else ".".join(names)

    def _resolve_parameters(self, given: dict[str, float]) -> dict[str, float]:
        declared = self.declared_parameters()
        unknown = sorted(set(given) - set(declared))
        if unknown:
            raise UnknownParameterError(
                f"{type(self).__name__} has no parameter '{unknown[0]}'",
                self.location,
                hint=did_you_mean(unknown[0], declared, "parameters"),
            )
        return {
            name: declaration.check(
                given.get(name, declaration.default), self._join(name), self.location
            )
            for name, declaration in declared.items()
        }

    def _resolve_starts(self, given: dict) -> dict[str, tuple[float | None, bool]]:
        """Start values by local variable name (``v``, ``flange.s``): (value, fixed)."""
        allowed = set(self.declared_variables())
        for port_name, port in self.declared_ports().items():
            allowed.update(f"{port_name}.{q.name}" for q in port.domain.quantities)
        unknown = sorted(set(given) - allowed)
        if unknown:
            raise UnknownParameterError(
                f"{type(self).__name__} has no variable '{unknown[0]}' to give a start value",
                self.location,
                hint=did_you_mean(unknown[0], allowed, "variables"),
            )
        starts = {}
        for name, value in given.items():
            fixed = False
            if isinstance(value, Mapping):
                fixed = bool(value.get("fixed", False))
                value = value.get("start")
            try:
                if isinstance(value, bool):
                    raise TypeError("a true/false value is not a start value")
                number = None if value is None else float(value)
            except (TypeError, ValueError):
                raise InputDataError(
                    f"start value of '{self._join(name)}' must be a number, got "
                    f"{shorten(repr(value))}",
                    self.location,
                ) from None
            starts[name] = (number, fixed)
        return starts

    # -- what the compiler reads ------------------------------------------------------------
    def content(self) -> ComponentContent:
        """Symbols, values and equations of this instance, for the flatten pass."""
        out = ComponentContent()
        component_name = self.path
        for name, declaration in self.declared_parameters().items():
            out.parameters.append(
                ParameterInstance(
                    self._symbols[name],
                    self._join(name),
                    self._values[name],
                    declaration,
                    component_name,
                )
            )
        for name, declaration in self.declared_derived().items():
            if declaration.expression is not None:
                expression, arguments = sympy.sympify(declaration.expression(self)), ()
            else:
                expression = None
                arguments = tuple(self._symbols[a] for a in declaration.arguments)
            out.derived.append(
                DerivedInstance(
                    self._symbols[name],
                    self._join(name),
                    declaration,
                    expression,
                    arguments,
                    component_name,
                )
            )
        for name, declaration in self.declared_variables().items():
            start, fixed = self._starts.get(name, (declaration.start, declaration.fixed))
            out.variables.append(
                VariableInstance(
                    self._symbols[name],
                    self._join(name),
                    declaration.unit,
                    start,
                    fixed,
                    declaration.nominal,
                    declaration.description,
                    component_name,
                )
            )
        for port_name in self.declared_ports():
            port = self._symbols[port_name]
            out.ports.append(port)
            for quantity in port.domain.quantities:
                start, fixed = self._starts.get(f"{port_name}.{quantity.name}", (None, False))
                out.variables.append(
                    VariableInstance(
                        port.symbols[quantity.name],
                        port.path + "." + quantity.name,
                        quantity.unit,
                        start,
                        fixed,
                        quantity.nominal,
                        quantity.description,
                        component_name,
                    )
                )
        for equation in self.equations():
            if isinstance(equation, sympy.Equality):
                equation = equation.lhs - equation.rhs
            out.equations.append(sympy.sympify(equation))
        return out

    @classmethod
    def describe(cls) -> dict:
        """Ports and parameters, for ``acausal components``."""
        return {
            "description": (cls.__doc__ or "").strip().split("\n")[0],
            "ports": {
                name: {
                    "domain": port.domain.name,
                    "optional": port.optional,
                    "direction": port.direction,
                }
                for name, port in cls.declared_ports().items()
            },
            "parameters": {
                name: {
                    "default": p.default,
                    "unit": p.unit,
                    "bounds": list(p.bounds),
                    "description": p.description,
                }
                for name, p in cls.declared_parameters().items()
            },
            "variables": {
                name: {"start": v.start, "unit": v.unit, "description": v.description}
                for name, v in cls.declared_variables().items()
            },
        }
