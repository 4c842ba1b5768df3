"""Index reduction applied to the symbols, and the choice of states.

Pantelides (on integers, :mod:`acausal.compile.pantelides`) says which equations
to differentiate; here sympy differentiates exactly those, in the order they were
created. Then the dummy-derivative method (:mod:`acausal.compile.state_selection`)
picks the states: each differentiated ("lower") equation demotes one candidate (a
variable that appears differentiated) to an algebraic unknown solved from it.

Static selection fails where a pivot of the lower equations passes through zero
(a pendulum released horizontally, whose x and y each become unsuitable as a
state somewhere on the swing). When a valid selection's pivot block depends on
the state, every valid selection becomes a *mode* of the generated code, and the
integrator switches to the best-conditioned mode as it goes (dynamic state
selection, as OpenModelica does by default). Where the pivots are constant
(rigidly joined masses: s1 = s2), one static selection is exact everywhere.
"""

from __future__ import annotations

import itertools
import random
from dataclasses import dataclass

import sympy

from acausal.compile.differentiate import time_derivative
from acausal.compile.pantelides import pantelides
from acausal.compile.state_selection import state_selections
from acausal.compile.system import EquationSystem
from acausal.errors import SingularSystemError

MAX_MODES = 16
ENUMERATED_PER_COMPONENT = 64
MODES_PER_COMPONENT = 8


@dataclass
class Mode:
    """One choice of states: the demoted candidates and the states left."""

    demoted: list[int]
    states: list[int]


@dataclass
class ReducedSystem:
    """The index-reduced system: all equations (originals and derivatives), modes, selection data."""

    system: EquationSystem
    differentiations: list[int]
    candidates: list[int]
    lower_equations: list[int]
    modes: list[Mode]
    dynamic: bool
    input_orders: dict[sympy.Symbol, int]


def reduce_index(system: EquationSystem, preference_of) -> ReducedSystem:
    """Run Pantelides, differentiate the selected equations, and enumerate the modes.

    ``preference_of(symbol)`` ranks candidates: lower means "rather demote".
    """
    original_equations = len(system.residuals)
    result = pantelides(system.structure())
    for new_index, of_index in result.new_variables:
        symbol = system.derivatives.of(system.variables[of_index])
        assert system.add_variable(symbol) == new_index, "variable order must follow Pantelides"
    for new_index, source_index in result.derivative_equations:
        residual = time_derivative(
            system.residuals[source_index], system.derivatives, system.constants
        )
        system.residuals.append(residual)
        system.origins.append("d/dt of " + system.origins[source_index])
        system.locations.append(system.locations[source_index])
        assert len(system.residuals) - 1 == new_index, "equation order must follow Pantelides"
    structure = result.structure
    input_orders = _input_orders(system)

    candidates = [v for v in range(structure.n_vars) if structure.var_derivative[v] != -1]
    lower = [e for e in range(len(structure.incidence)) if structure.eq_derivative[e] != -1]
    if not lower:
        return ReducedSystem(
            system,
            result.differentiations,
            candidates,
            [],
            [Mode([], candidates)],
            False,
            input_orders,
        )

    preference = [preference_of(system.variables[v]) for v in range(structure.n_vars)]
    components = state_selections(result, preference, max_per_component=ENUMERATED_PER_COMPONENT)
    candidate_set = set(candidates)
    links = {
        a: {b for b in linked if b in candidate_set}
        for a, linked in _derivative_links(system, original_equations).items()
    }
    choices, dynamic = [], False
    for component in components:
        valid = [
            s
            for s in component.selections
            if _follows_links(s.demoted, links)
            and _nonsingular(system, component.equations, s.demoted)
        ]
        # Keep user variables as states where possible: (x, vx) rather than (x, der(x)).
        natural = [
            s
            for s in valid
            if not any(system.derivatives.base(system.variables[v])[1] for v in s.states)
        ]
        valid = (natural or valid)[:MODES_PER_COMPONENT]
        if not valid:
            names = ", ".join(system.variables[v].name for v in component.candidates)
            raise SingularSystemError(
                "after index reduction no choice of states makes the constraint equations solvable "
                f"(candidates: {names})",
                system.locations[component.equations[0]],
                hint="the constraints may be redundant or contradictory; check the equations named",
            )
        if _constant_pivots(system, component.equations, valid[0].demoted):
            choices.append([valid[0]])
        else:
            choices.append(valid)
            dynamic = dynamic or len(valid) > 1
    modes = []
    for combination in itertools.islice(itertools.product(*choices), MAX_MODES):
        demoted = sorted(set().union(*(set(s.demoted) for s in combination)))
        modes.append(Mode(demoted, [v for v in candidates if v not in set(demoted)]))
    return ReducedSystem(
        system, result.differentiations, candidates, lower, modes, dynamic, input_orders
    )


def _derivative_links(system: EquationSystem, original_equations: int) -> dict[int, set[int]]:
    """Variables tied to a derivative by an equation ``der(a) = ±b`` (as a mass's der(s) = v).

    If ``a`` is demoted to algebraic, ``b`` is in substance its derivative and is
    demoted too; a mode that integrated ``b`` while solving ``a`` from a constraint
    would mix levels of the same motion.
    """
    links: dict[int, set[int]] = {}
    for residual in system.residuals[:original_equations]:
        symbols = [s for s in residual.free_symbols if s in system.index_of]
        if len(symbols) != 2 or not residual.free_symbols <= set(symbols) | system.constants:
            continue
        for derivative, other in (symbols, symbols[::-1]):
            base = system.derivatives.antiderivative.get(derivative)
            if (
                base is None
                or base not in system.index_of
                or other in system.derivatives.antiderivative
            ):
                continue
            a, b = sympy.diff(residual, derivative), sympy.diff(residual, other)
            if a.is_Number and b.is_Number and a != 0 and abs(a) == abs(b):
                links.setdefault(system.index_of[base], set()).add(system.index_of[other])
    return links


def _follows_links(demoted, links) -> bool:
    chosen = set(demoted)
    return all(b in chosen for a in chosen for b in links.get(a, ()))


def _input_orders(system: EquationSystem) -> dict[sympy.Symbol, int]:
    """How many time derivatives of each input the equations use."""
    orders = {symbol: 0 for symbol in system.input_symbols}
    for residual in system.residuals:
        for symbol in residual.free_symbols:
            base, order = system.derivatives.base(symbol)
            if base in orders:
                orders[base] = max(orders[base], order)
    return orders


def selection_jacobian(system: EquationSystem, equations, columns) -> sympy.Matrix:
    """d(lower equations)/d(candidates), the pivot block of state selection."""
    return sympy.Matrix(
        [[sympy.diff(system.residuals[e], system.variables[v]) for v in columns] for e in equations]
    )


def _nonsingular(system: EquationSystem, equations, demoted) -> bool:
    """Whether the pivot block is nonsingular at two random points (not identically singular)."""
    matrix = selection_jacobian(system, equations, demoted)
    symbols = sorted(matrix.free_symbols, key=lambda s: s.name)
    generator = random.Random(1234)
    for _ in range(2):
        values = {s: generator.uniform(0.5, 1.5) for s in symbols}
        numeric = matrix.xreplace(values).evalf()
        try:
            if abs(float(numeric.det())) > 1e-9:
                return True
        except TypeError:
            continue
    return False


def _constant_pivots(system: EquationSystem, equations, demoted) -> bool:
    matrix = selection_jacobian(system, equations, demoted)
    return matrix.free_symbols <= system.constants
