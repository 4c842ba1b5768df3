"""Hoist parameter-only subexpressions out of the right-hand side.

An orifice's gain Cd·A·sqrt(2ρ) or a chamber's V/β does not change during a
simulation, yet as written it would be recomputed at every right-hand-side call.
This pass replaces each maximal subexpression of parameters alone by a symbol of
its own, evaluated once per simulation with the derived parameters (so a design
change still never recompiles).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy
from sympy.functions.elementary.piecewise import ExprCondPair

from acausal.compile.lower import Assignment, ImplicitBlock, LoweredMode


@dataclass
class HoistedParameter:
    """A parameter-only subexpression computed once per simulation."""

    symbol: sympy.Symbol
    expression: sympy.Expr
    declaration: None = None


@dataclass
class Hoister:
    constants: set
    hoisted: list[HoistedParameter] = field(default_factory=list)
    _by_expression: dict = field(default_factory=dict)

    def _name(self, expression: sympy.Expr) -> sympy.Expr:
        symbol = self._by_expression.get(expression)
        if symbol is None:
            symbol = sympy.Symbol(f"hoisted:{len(self.hoisted)}", real=True)
            self._by_expression[expression] = symbol
            self.hoisted.append(HoistedParameter(symbol, expression))
        return symbol

    def _constant(self, expression) -> bool:
        # Conditions of a Piecewise stay where they are (a Symbol is a Boolean in sympy).
        condition = isinstance(
            expression, (sympy.logic.boolalg.BooleanFunction, sympy.core.relational.Relational)
        )
        return not condition and expression.free_symbols <= self.constants

    def expression(self, expression: sympy.Expr) -> sympy.Expr:
        if expression.is_Atom:
            return expression
        if isinstance(expression, ExprCondPair):  # a Piecewise branch: hoist in its value only
            return ExprCondPair(self.expression(expression.expr), expression.cond)
        if self._constant(expression) and expression.free_symbols:
            return self._name(expression)
        if isinstance(expression, (sympy.Add, sympy.Mul)):
            constant = [a for a in expression.args if self._constant(a)]
            varying = [self.expression(a) for a in expression.args if not self._constant(a)]
            if sum(1 for a in constant if a.free_symbols) and (
                len(constant) > 1 or not constant[0].is_Atom
            ):
                constant = [self._name(expression.func(*constant))]
            return expression.func(*constant, *varying)
        return expression.func(*[self.expression(a) for a in expression.args])

    def mode(self, mode: LoweredMode) -> LoweredMode:
        steps = []
        for step in mode.steps:
            if isinstance(step, Assignment):
                steps.append(Assignment(step.variable, self.expression(step.expression)))
            else:
                steps.append(
                    ImplicitBlock(
                        step.tearing,
                        [Assignment(a.variable, self.expression(a.expression)) for a in step.inner],
                        [self.expression(r) for r in step.residuals],
                        step.linear,
                        step.origins,
                    )
                )
        return LoweredMode(mode.states, mode.state_derivatives, steps, mode.loops)


def hoist_parameters(
    modes: list[LoweredMode], constants: set
) -> tuple[list[LoweredMode], list[HoistedParameter]]:
    """The modes with parameter-only subexpressions replaced, and the hoisted definitions."""
    hoister = Hoister(set(constants))
    return [hoister.mode(m) for m in modes], hoister.hoisted
