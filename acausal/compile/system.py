"""The symbolic system between passes, and its integer incidence structure.

Structural passes (matching, Pantelides, BLT, tearing) see only the integer
:class:`~acausal.compile.structure.Structure` built here; sympy is touched again
only to differentiate the equations Pantelides selects and to solve blocks.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy

from acausal.compile.differentiate import Derivatives
from acausal.compile.structure import Structure
from acausal.errors import Location


@dataclass
class EquationSystem:
    """Residual equations over indexed variables (derivatives are variables of their own)."""

    residuals: list[sympy.Expr]
    origins: list[str]
    locations: list[Location]
    variables: list[sympy.Symbol]
    derivatives: Derivatives
    constants: set[sympy.Symbol]
    input_symbols: set[sympy.Symbol]
    written: list[sympy.Expr] = field(default_factory=list)  # residuals as written, for messages
    index_of: dict[sympy.Symbol, int] = field(default_factory=dict)

    def __post_init__(self):
        self.index_of = {symbol: i for i, symbol in enumerate(self.variables)}

    def add_variable(self, symbol: sympy.Symbol) -> int:
        if symbol not in self.index_of:
            self.index_of[symbol] = len(self.variables)
            self.variables.append(symbol)
        return self.index_of[symbol]

    def is_input_derivative(self, symbol: sympy.Symbol) -> bool:
        return self.derivatives.base(symbol)[0] in self.input_symbols

    def incidence(self, residual: sympy.Expr) -> set[int]:
        return {self.index_of[s] for s in residual.free_symbols if s in self.index_of}

    def structure(self) -> Structure:
        """The integer incidence with derivative links."""
        var_derivative = [-1] * len(self.variables)
        for symbol, index in self.index_of.items():
            derivative = self.derivatives.derivative.get(symbol)
            if derivative is not None and derivative in self.index_of:
                var_derivative[index] = self.index_of[derivative]
        return Structure(
            n_vars=len(self.variables),
            incidence=[self.incidence(r) for r in self.residuals],
            var_derivative=var_derivative,
            eq_derivative=[-1] * len(self.residuals),
        )


def build_system(
    equations, unknowns, derivatives: Derivatives, constants, input_symbols
) -> EquationSystem:
    """Index the unknowns and every derivative symbol that appears (with its antiderivatives)."""
    variables = list(unknowns)
    known = set(variables)
    appearing = set()
    for equation in equations:
        appearing |= equation.residual.free_symbols
    for symbol in sorted(appearing - known, key=lambda s: s.name):
        base, order = derivatives.base(symbol)
        if order == 0 or base in input_symbols or base in constants:
            continue
        chain = [symbol]
        while chain[-1] in derivatives.antiderivative:
            chain.append(derivatives.antiderivative[chain[-1]])
        for member in reversed(chain):
            if member not in known:
                known.add(member)
                variables.append(member)
    return EquationSystem(
        residuals=[e.residual for e in equations],
        origins=[e.origin for e in equations],
        locations=[e.location for e in equations],
        variables=variables,
        derivatives=derivatives,
        constants=set(constants),
        input_symbols=set(input_symbols),
        written=[e.written if e.written is not None else e.residual for e in equations],
    )
