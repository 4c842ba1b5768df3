"""Block-lower-triangular sorting and tearing, on integer incidence only.

Sorting turns a matched system into a sequence of blocks, each solved for its
own variables once the blocks before it are solved. Tearing turns an algebraic
loop into a few tearing variables and residual equations plus a sequence of
explicit assignments for the other variables, so Newton's method only works on
the tearing variables.
"""

from __future__ import annotations

import heapq
from collections.abc import Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass

import networkx as nx

from acausal.compile.structure import maximum_matching

__all__ = ["Block", "Tearing", "block_lower_triangular", "check_tearing", "tear"]

# Tearing compares at most this many variables tied for the most appearances.
_MAX_TIED = 64
# Largest number of tearing variables for which the reduced incidence is built.
_MAX_REDUCED_CHECK = 256


@dataclass
class Block:
    """Equations solved together for as many variables.

    ``equations[i]`` is matched to ``variables[i]``; equations are sorted.
    """

    equations: list[int]
    variables: list[int]


@dataclass
class Tearing:
    """How to solve one block.

    Attributes
    ----------
    inner:
        ``(equation, variable)`` in solve order: once the tearing variables are
        guessed, each equation is solved explicitly for its variable.
    tearing_variables:
        The variables iterated on, sorted.
    residual_equations:
        The equations left as residuals, sorted; as many as tearing variables.
    fallback:
        True if the greedy result was unusable and every variable was torn.
    """

    inner: list[tuple[int, int]]
    tearing_variables: list[int]
    residual_equations: list[int]
    fallback: bool = False


def block_lower_triangular(
    incidence: Sequence[Collection[int]],
    equations: Iterable[int],
    unknowns: Iterable[int],
    matching: Mapping[int, int],
) -> list[Block]:
    """Sort matched equations into strongly connected blocks, in solve order.

    Parameters
    ----------
    incidence:
        ``incidence[e]``: the variables of equation ``e``.
    equations:
        The equations to sort.
    unknowns:
        The variables they are solved for; every other variable is known.
    matching:
        Equation -> variable, a perfect matching between ``equations`` and ``unknowns``.

    Returns
    -------
    list[Block]
        Every unknown used by a block is solved by that block or an earlier one.
        Within a block equations are sorted; blocks that could go in either
        order are ordered by their smallest equation.
    """
    equation_list = sorted(set(equations))
    unknown_set = set(unknowns)
    solved_by: dict[int, int] = {}
    for equation in equation_list:
        if equation not in matching:
            raise ValueError(f"equation {equation} is not matched")
        variable = matching[equation]
        if variable not in unknown_set:
            raise ValueError(f"equation {equation} is matched to {variable}, not an unknown")
        if variable in solved_by:
            raise ValueError(f"variable {variable} is matched to two equations")
        solved_by[variable] = equation
    if len(solved_by) != len(unknown_set):
        missing = sorted(unknown_set - set(solved_by))
        raise ValueError(f"unknowns without an equation: {missing[:10]}")

    # Edge e' -> e when e uses the variable e' is solved for: e' goes first.
    graph = nx.DiGraph()
    graph.add_nodes_from(equation_list)
    for equation in equation_list:
        own = matching[equation]
        for variable in sorted(incidence[equation]):
            if variable != own and variable in solved_by:
                graph.add_edge(solved_by[variable], equation)

    components = [sorted(component) for component in nx.strongly_connected_components(graph)]
    components.sort()  # canonical numbering of the condensation, by smallest equation
    condensed = nx.condensation(graph, scc=[set(component) for component in components])
    # condensation numbers its nodes in the order of the given components.
    order = nx.lexicographical_topological_sort(condensed, key=lambda node: components[node][0])
    return [
        Block(list(components[node]), [matching[e] for e in components[node]]) for node in order
    ]


def tear(
    block: Block,
    incidence: Sequence[Collection[int]],
    solvable: Collection[tuple[int, int]],
) -> Tearing:
    """Choose tearing variables and residual equations for a block (greedy).

    Repeatedly, an equation with exactly one unknown left is solved for it if
    the pair is in ``solvable``; when no such equation exists, the variable in
    the most remaining equations is torn (ties: the one that makes the most
    equations solvable at once, then the smallest index). An equation with no
    unknown left becomes a residual.

    Parameters
    ----------
    block:
        The block; its variables are the unknowns, every other variable is known.
    incidence:
        ``incidence[e]``: the variables of equation ``e``.
    solvable:
        ``(equation, variable)`` pairs where the equation can be solved
        explicitly for the variable.

    Returns
    -------
    Tearing
        If the greedy result is not square or its residuals are structurally
        singular in the tearing variables, every variable is torn instead
        (``fallback=True``).
    """
    block_variables = set(block.variables)
    if len(block_variables) != len(block.variables) or len(set(block.equations)) != len(
        block.equations
    ):
        raise ValueError("a block lists an equation or a variable twice")
    solvable_set = solvable if isinstance(solvable, (set, frozenset)) else set(solvable)
    unknowns_of = {e: sorted(block_variables.intersection(incidence[e])) for e in block.equations}
    equations_of: dict[int, list[int]] = {v: [] for v in block.variables}
    for equation in sorted(block.equations):
        for variable in unknowns_of[equation]:
            equations_of[variable].append(equation)

    remaining_equations = set(block.equations)
    unknown = set(block.variables)
    unknown_count = {e: len(unknowns_of[e]) for e in block.equations}
    # Number of remaining equations each unknown appears in.
    appearances = {v: len(equations_of[v]) for v in block.variables}

    inner: list[tuple[int, int]] = []
    torn: list[int] = []
    residuals: list[int] = []
    ready: list[int] = []  # heap of equations with one unknown left
    most_used = [(-appearances[v], v) for v in block.variables]  # lazy max-heap
    heapq.heapify(most_used)

    def single_unknown(equation: int) -> int:
        return next(v for v in unknowns_of[equation] if v in unknown)

    def remove_equation(equation: int) -> None:
        remaining_equations.discard(equation)
        for variable in unknowns_of[equation]:
            if variable in unknown:
                appearances[variable] -= 1
                heapq.heappush(most_used, (-appearances[variable], variable))

    def remove_unknown(variable: int) -> None:
        unknown.discard(variable)
        for equation in equations_of[variable]:
            if equation not in remaining_equations:
                continue
            unknown_count[equation] -= 1
            if unknown_count[equation] == 1:
                heapq.heappush(ready, equation)
            elif unknown_count[equation] == 0:
                residuals.append(equation)
                remove_equation(equation)

    def choose_tearing_variable() -> int:
        """The unknown in the most remaining equations; ties broken by how many it frees."""
        # Drop stale heap entries (torn or solved variables, outdated counts).
        while most_used[0][1] not in unknown or -most_used[0][0] != appearances[most_used[0][1]]:
            heapq.heappop(most_used)
        best_count = -most_used[0][0]
        # The tied variables come off the heap by increasing index; only the
        # first few are compared, which bounds the cost of a tear.
        tied: list[int] = []
        while most_used and -most_used[0][0] == best_count and len(tied) < _MAX_TIED:
            _, variable = heapq.heappop(most_used)
            if variable in unknown and appearances[variable] == best_count:
                tied.append(variable)
        for variable in tied:  # back on the heap; the chosen one goes stale when torn
            heapq.heappush(most_used, (-best_count, variable))

        def freed(variable: int) -> int:
            # Equations left with one unknown, solvable for it, if this variable is torn.
            count = 0
            for equation in equations_of[variable]:
                if equation in remaining_equations and unknown_count[equation] == 2:
                    other = next(v for v in unknowns_of[equation] if v in unknown and v != variable)
                    count += (equation, other) in solvable_set
            return count

        return min(tied, key=lambda variable: (-freed(variable), variable))

    for equation in sorted(block.equations):
        if unknown_count[equation] == 0:
            residuals.append(equation)
            remove_equation(equation)
        elif unknown_count[equation] == 1:
            heapq.heappush(ready, equation)

    while remaining_equations:
        assigned = False
        while ready:
            equation = heapq.heappop(ready)
            if equation not in remaining_equations or unknown_count[equation] != 1:
                continue
            variable = single_unknown(equation)
            if (equation, variable) not in solvable_set:
                continue  # stays until its unknown is torn and it becomes a residual
            inner.append((equation, variable))
            remove_equation(equation)
            remove_unknown(variable)
            assigned = True
            break
        if assigned or not remaining_equations:
            continue
        variable = choose_tearing_variable()
        torn.append(variable)
        remove_unknown(variable)

    result = Tearing(inner, sorted(torn), sorted(residuals))
    if unknown or not _residuals_nonsingular(result, block, incidence, block_variables):
        return Tearing([], sorted(block.variables), sorted(block.equations), fallback=True)
    return result


def _residuals_nonsingular(
    tearing: Tearing,
    block: Block,
    incidence: Sequence[Collection[int]],
    block_variables: set[int],
) -> bool:
    """Whether the residuals, as functions of the tearing variables, have a perfect matching.

    The reduced incidence (residuals x tearing variables, through the inner
    assignments) can be dense, so it is only built for up to
    ``_MAX_REDUCED_CHECK`` tearing variables. Beyond that the block's own perfect
    matching is checked instead, which is equivalent: generically
    ``det(block) = ±det(inner) * det(reduced)`` with ``det(inner) != 0``, since the
    inner part is triangular with solvable pivots.
    """
    if len(tearing.tearing_variables) != len(tearing.residual_equations):
        return False
    if not tearing.tearing_variables:
        return True
    if len(tearing.tearing_variables) > _MAX_REDUCED_CHECK:
        paired = all(
            variable in incidence[equation]
            for equation, variable in zip(block.equations, block.variables, strict=True)
        )
        if paired:
            return True
        n_vars = 1 + max(max(incidence[e], default=-1) for e in block.equations)
        matching = maximum_matching(incidence, n_vars, block_variables, equations=block.equations)
        return len(matching) == len(block.equations)
    position = {v: i for i, v in enumerate(tearing.tearing_variables)}
    # Which tearing variables each block variable depends on, as a bit set.
    depends = {v: 1 << i for v, i in position.items()}
    for equation, variable in tearing.inner:
        mask = 0
        for other in incidence[equation]:
            if other != variable and other in block_variables:
                mask |= depends[other]
        depends[variable] = mask
    reduced = []
    for equation in tearing.residual_equations:
        mask = 0
        for other in incidence[equation]:
            if other in block_variables:
                mask |= depends[other]
        reduced.append({i for i in range(len(position)) if mask >> i & 1})
    matching = maximum_matching(reduced, len(position))
    return len(matching) == len(position)


def check_tearing(
    tearing: Tearing,
    block: Block,
    incidence: Sequence[Collection[int]],
    solvable: Collection[tuple[int, int]],
) -> None:
    """Raise ``ValueError`` unless ``tearing`` is a valid way to solve ``block``.

    Valid means: every block equation is inner or residual and every block
    variable inner or torn, exactly once; residuals and tearing variables are as
    many; and with the tearing variables known, each inner equation, at its turn,
    has exactly its own variable left unknown and is solvable for it.
    """
    block_variables = set(block.variables)
    inner_equations = [e for e, _ in tearing.inner]
    inner_variables = [v for _, v in tearing.inner]
    if sorted(inner_equations + list(tearing.residual_equations)) != sorted(block.equations):
        raise ValueError("inner and residual equations do not partition the block's equations")
    if sorted(inner_variables + list(tearing.tearing_variables)) != sorted(block.variables):
        raise ValueError("inner and tearing variables do not partition the block's variables")
    if len(tearing.tearing_variables) != len(tearing.residual_equations):
        raise ValueError("not as many residual equations as tearing variables")
    known = set(tearing.tearing_variables)
    for equation, variable in tearing.inner:
        left = (set(incidence[equation]) & block_variables) - known
        if left != {variable}:
            raise ValueError(
                f"equation {equation} has unknowns {sorted(left)} at its turn, not just {variable}"
            )
        if (equation, variable) not in solvable:
            raise ValueError(f"equation {equation} cannot be solved explicitly for {variable}")
        known.add(variable)
