"""Alias elimination: remove equations of the form a = b, a = -b and a = constant.

Connections produce many such equations (equal positions and pressures at a
node, opposite forces at a two-port node). Each one removes an unknown and an
equation before the structural passes, which keeps them small. Derivatives follow
their variable: if b = -a then der(b) = -der(a). Start values migrate to the
variable that is kept, and the eliminated one is recovered after simulation as
``sign * kept + offset``.

Which of two aliased variables is kept: one with a fixed start value first, then
one that appears differentiated (a likely state), then one with a start value,
then the shorter path (a component's own variable rather than a deep port), then
the one declared first.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy

from acausal.compile.flatten import FlatEquation, FlatSystem


@dataclass
class AliasResult:
    equations: list[FlatEquation]
    unknowns: list[sympy.Symbol]
    substitutions: dict[sympy.Symbol, sympy.Expr]
    eliminated_equations: int
    notes: list[str] = field(default_factory=list)


def eliminate_aliases(system: FlatSystem) -> AliasResult:
    """Eliminate aliases in place of a copy of ``system``'s equations; see the module docstring."""
    unknowns = set(system.variables)
    constants = system.constants
    derivatives = system.derivatives
    equations = list(system.equations)
    residuals = [e.residual for e in equations]
    containing: dict[sympy.Symbol, set[int]] = {}
    for index, residual in enumerate(residuals):
        for symbol in residual.free_symbols:
            containing.setdefault(symbol, set()).add(index)

    differentiated = {derivatives.base(d)[0] for d in derivatives.antiderivative}
    substitutions: dict[sympy.Symbol, sympy.Expr] = {}
    removed: set[int] = set()
    notes: list[str] = []

    declared_order = {symbol: i for i, symbol in enumerate(system.variables)}

    def priority(symbol):
        variable = system.variables[symbol]
        return (
            variable.fixed and variable.start is not None,
            symbol in differentiated,
            variable.start is not None,
            -variable.path.count("."),
            -declared_order[symbol],  # else the one declared first
        )

    def substitute(mapping: dict[sympy.Symbol, sympy.Expr]) -> None:
        touched = set().union(*(containing.get(s, set()) for s in mapping)) - removed
        for index in touched:
            new = residuals[index].xreplace(mapping)
            for symbol in new.free_symbols:
                containing.setdefault(symbol, set()).add(index)
            residuals[index] = new
        for key, value in substitutions.items():
            if value.free_symbols & mapping.keys():
                substitutions[key] = value.xreplace(mapping)
        substitutions.update(mapping)

    def eliminate(
        old: sympy.Symbol, new_value: sympy.Expr, sign, kept: sympy.Symbol | None
    ) -> None:
        mapping = {old: new_value}
        # Derivatives follow: der(old) = sign * der(kept), or 0 for a constant.
        chain_old, chain_kept = old, kept
        while chain_old in derivatives.derivative:
            chain_old = derivatives.derivative[chain_old]
            if kept is None:
                mapping[chain_old] = sympy.Integer(0)
            else:
                chain_kept = derivatives.of(chain_kept)
                mapping[chain_old] = sign * chain_kept
        _migrate_start(system, old, kept, sign, new_value, notes)
        substitute(mapping)

    changed = True
    while changed:
        changed = False
        for index in range(len(residuals)):
            if index in removed:
                continue
            relation = _alias_relation(residuals[index], unknowns - substitutions.keys(), constants)
            if relation is None:
                continue
            removed.add(index)
            changed = True
            if len(relation) == 2:
                symbol, value = relation
                eliminate(symbol, value, 1, None)
                continue
            a, b, ratio = relation  # a = ratio * b, ratio = +-1
            keep, drop = (a, b) if priority(a) >= priority(b) else (b, a)
            eliminate(drop, ratio * keep, ratio, keep)

    kept_equations = [
        FlatEquation(
            residuals[i],
            equations[i].origin,
            equations[i].location,
            equations[i].written or equations[i].residual,
        )
        for i in range(len(equations))
        if i not in removed
    ]
    remaining = [s for s in system.variables if s not in substitutions]
    return AliasResult(kept_equations, remaining, substitutions, len(removed), notes)


def _alias_relation(residual: sympy.Expr, unknowns: set, constants: set):
    """Recognise ``a = const`` → (a, value) or ``a = ±b`` → (a, b, ±1); else None."""
    symbols = residual.free_symbols
    present = symbols & unknowns
    if not present or len(present) > 2 or not symbols <= unknowns | constants:
        return None
    if len(present) == 1:
        (symbol,) = present
        coefficient = sympy.diff(residual, symbol)
        if not coefficient.is_Number or coefficient == 0:
            return None
        rest = sympy.expand(residual - coefficient * symbol)
        if rest.free_symbols & unknowns:
            return None
        return symbol, -rest / coefficient
    if symbols - present:
        return None
    a, b = sorted(present, key=lambda s: s.name)
    coefficient_a, coefficient_b = sympy.diff(residual, a), sympy.diff(residual, b)
    if not (coefficient_a.is_Number and coefficient_b.is_Number) or coefficient_a == 0:
        return None
    if sympy.expand(residual - coefficient_a * a - coefficient_b * b) != 0:
        return None
    ratio = -coefficient_b / coefficient_a
    if ratio not in (1, -1):
        return None
    return a, b, ratio


def _migrate_start(system: FlatSystem, old, kept, sign, value, notes: list[str]) -> None:
    """Carry a start value of the eliminated variable over to the one kept."""
    dropped = system.variables[old]
    if dropped.start is None:
        return
    if kept is None:
        if (
            dropped.fixed
            and value.is_Number
            and abs(float(value) - dropped.start) > 1e-12 * (1 + abs(dropped.start))
        ):
            notes.append(
                f"fixed start {dropped.path} = {dropped.start:g} conflicts with {dropped.path} = {value}"
            )
        return
    target = system.variables[kept]
    carried = sign * dropped.start
    if target.start is None or (dropped.fixed and not target.fixed):
        target.start = float(carried)
        target.fixed = target.fixed or dropped.fixed
    elif (
        dropped.fixed and target.fixed and abs(target.start - carried) > 1e-12 * (1 + abs(carried))
    ):
        notes.append(
            f"fixed starts conflict: {dropped.path} = {dropped.start:g} but {target.path} = {target.start:g} "
            f"(they are joined); kept {target.path}"
        )
