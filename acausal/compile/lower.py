"""Lower: the index-reduced DAE becomes, per mode, an ODE with ordered assignments.

Given the states of a mode, every other variable is an unknown. A matching of
equations to unknowns, then BLT (strongly connected components in topological
order) gives a sequence of blocks. A scalar block linear in its unknown becomes
an explicit assignment; anything else becomes an implicit block: tearing picks a
few variables (the tearing variables) such that the others follow one after
another from explicit assignments, and Newton's method (one exact step when the
block is linear) solves the residual equations for the tearing variables in the
generated code.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from acausal.compile.blt import Block, block_lower_triangular, tear
from acausal.compile.index_reduction import Mode, ReducedSystem
from acausal.compile.structure import maximum_matching
from acausal.errors import SingularSystemError


@dataclass
class Assignment:
    """``variable = expression``, explicit."""

    variable: sympy.Symbol
    expression: sympy.Expr


@dataclass
class ImplicitBlock:
    """Residuals solved by Newton for the tearing variables, with explicit inner assignments."""

    tearing: list[sympy.Symbol]
    inner: list[Assignment]
    residuals: list[sympy.Expr]
    linear: bool
    origins: list[str]


Step = Assignment | ImplicitBlock


@dataclass
class LoweredMode:
    states: list[sympy.Symbol]
    state_derivatives: list[sympy.Symbol]
    steps: list[Step]
    loops: list[dict]


def lower_mode(reduced: ReducedSystem, mode: Mode) -> LoweredMode:
    """Sort and solve the system for one choice of states."""
    system = reduced.system
    structure_incidence = [system.incidence(r) for r in system.residuals]
    states = set(mode.states)
    unknowns = [v for v in range(len(system.variables)) if v not in states]
    matching = maximum_matching(
        structure_incidence, len(system.variables), eligible_vars=set(unknowns)
    )
    if len(matching) != len(system.residuals) or len(unknowns) != len(system.residuals):
        unmatched = [system.origins[e] for e in range(len(system.residuals)) if e not in matching]
        raise SingularSystemError(
            "the system is structurally singular once the states are chosen; unmatched: "
            + "; ".join(unmatched[:5]),
            system.locations[next(iter(set(range(len(system.residuals))) - set(matching)), 0)],
        )
    blocks = block_lower_triangular(
        structure_incidence, list(range(len(system.residuals))), unknowns, matching
    )
    steps: list[Step] = []
    loops = []
    for block in blocks:
        steps.append(_solve_block(system, structure_incidence, block))
        if len(block.equations) > 1:
            step = steps[-1]
            loops.append({"size": len(block.equations), "tearing_variables": len(step.tearing)})
    derivatives = [system.derivatives.derivative[system.variables[v]] for v in mode.states]
    return LoweredMode([system.variables[v] for v in mode.states], derivatives, steps, loops)


def _explicit_solution(
    residual: sympy.Expr, variable: sympy.Symbol, constants
) -> sympy.Expr | None:
    """``variable`` from ``residual = 0`` if the residual is linear in it, else None."""
    coefficient = sympy.diff(residual, variable)
    if coefficient == 0 or variable in coefficient.free_symbols:
        return None
    rest = residual.xreplace({variable: sympy.Integer(0)})
    return -rest / coefficient


def _solve_block(system, incidence, block: Block) -> Step:
    residuals = [system.residuals[e] for e in block.equations]
    variables = [system.variables[v] for v in block.variables]
    if len(block.equations) == 1:
        solution = _explicit_solution(residuals[0], variables[0], system.constants)
        if solution is not None:
            return Assignment(variables[0], solution)
        return ImplicitBlock(variables, [], residuals, False, [system.origins[block.equations[0]]])
    solvable = set()
    for equation in block.equations:
        residual = system.residuals[equation]
        for variable in incidence[equation] & set(block.variables):
            coefficient = sympy.diff(residual, system.variables[variable])
            # Only divide by coefficients that cannot vanish during the run (numbers, parameters).
            if coefficient != 0 and coefficient.free_symbols <= system.constants:
                solvable.add((equation, variable))
    torn = tear(block, incidence, solvable)
    inner = [
        Assignment(
            system.variables[v],
            _explicit_solution(system.residuals[e], system.variables[v], system.constants),
        )
        for e, v in torn.inner
    ]
    block_symbols = set(variables)
    linear = all(
        not (sympy.diff(r, s).free_symbols & block_symbols)
        for r in residuals
        for s in block_symbols
        if r.has(s)
    )
    return ImplicitBlock(
        [system.variables[v] for v in torn.tearing_variables],
        inner,
        [system.residuals[e] for e in torn.residual_equations],
        linear,
        [system.origins[e] for e in block.equations],
    )
