"""Time derivatives of expressions, with a symbol of its own for each derivative.

The derivative of variable ``x`` is the symbol ``der(x)``, of ``der(x)`` it is
``der(der(x))``, and so on; parameters have none, ``time`` has 1. The flatten
pass uses this to expand ``der`` of compound expressions, and index reduction
to differentiate the equations Pantelides selects.
"""

from __future__ import annotations

import sympy

from acausal.model.symbols import der, time


class Derivatives:
    """The derivative symbols of a system, created on demand and remembered both ways."""

    def __init__(self):
        self.derivative: dict[sympy.Symbol, sympy.Symbol] = {}
        self.antiderivative: dict[sympy.Symbol, sympy.Symbol] = {}

    def of(self, symbol: sympy.Symbol) -> sympy.Symbol:
        """The symbol for der(symbol), created if new."""
        existing = self.derivative.get(symbol)
        if existing is None:
            existing = sympy.Symbol(f"der({symbol.name})", real=True)
            self.derivative[symbol] = existing
            self.antiderivative[existing] = symbol
        return existing

    def base(self, symbol: sympy.Symbol) -> tuple[sympy.Symbol, int]:
        """The symbol this one is a derivative of, and how many times."""
        order = 0
        while symbol in self.antiderivative:
            symbol = self.antiderivative[symbol]
            order += 1
        return symbol, order

    def rename(self, old: sympy.Symbol, new: sympy.Symbol) -> None:
        """Forget ``old``'s chain (after alias elimination replaced it by ``new``)."""
        derivative = self.derivative.pop(old, None)
        if derivative is not None:
            self.antiderivative.pop(derivative, None)
            self.rename(derivative, self.of(new))


def time_derivative(expression: sympy.Expr, derivatives: Derivatives, constants) -> sympy.Expr:
    """d/dt of ``expression``; symbols in ``constants`` (parameters) have zero derivative."""
    expression = sympy.sympify(expression)
    total = sympy.Integer(0)
    for symbol in sorted(expression.free_symbols, key=lambda s: s.name):
        if symbol in constants:
            continue
        partial = sympy.diff(expression, symbol)
        if partial == 0:
            continue
        total += partial if symbol == time else partial * derivatives.of(symbol)
    return drop_distributions(total)


def expand_der(expression: sympy.Expr, derivatives: Derivatives, constants) -> sympy.Expr:
    """Replace every ``der(...)`` in ``expression`` by derivative symbols (chain rule inside)."""
    if not expression.has(der):
        return expression
    return expression.replace(
        der, lambda argument: time_derivative(argument, derivatives, constants)
    )


def drop_distributions(expression: sympy.Expr) -> sympy.Expr:
    """Derivatives of sign() and of Heaviside() are distributions; on smooth paths they are 0.

    Models regularise their discontinuities; an unregularised ``abs``/``sign``/``min``
    in a text equation is differentiated as the classical derivative away from the kink.
    """
    if expression.has(sympy.DiracDelta):
        expression = expression.replace(sympy.DiracDelta, lambda *args: sympy.Integer(0))
    return expression
