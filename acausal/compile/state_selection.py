"""Dummy-derivative state selection: which differentiated variables stay states.

Works on the integer :class:`~acausal.compile.structure.Structure` extended by
:func:`~acausal.compile.pantelides.pantelides`. Each differentiated ("lower")
equation demotes one candidate (a variable that appears differentiated) to an
algebraic variable solved from it (dummy derivatives, Mattsson and Söderlind
1993). Several valid selections are returned per coupled component, best first,
so that the compiler can switch between them at run time when one becomes
numerically singular.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass

from acausal.compile.pantelides import PantelidesResult
from acausal.compile.structure import Structure

__all__ = [
    "StateSelection",
    "StateSelectionComponent",
    "candidate_variables",
    "lower_equations",
    "state_selections",
]


@dataclass
class StateSelection:
    """One valid state selection of a component.

    Attributes
    ----------
    demoted:
        The candidates made algebraic (solved from the lower equations), sorted.
    states:
        The other candidates of the component, sorted; they are integrated.
    matching:
        Lower equation -> demoted variable, a perfect matching.
    score:
        Sum of the preferences of the demoted variables (lower is better).
    """

    demoted: list[int]
    states: list[int]
    matching: dict[int, int]
    score: float


@dataclass
class StateSelectionComponent:
    """Lower equations and candidates coupled through incidence or derivative links.

    Attributes
    ----------
    equations:
        The lower equations of the component, sorted.
    candidates:
        The candidates appearing in them, sorted (including any that can never be
        demoted because a derivative of theirs appears in no lower equation).
    selections:
        Valid selections, best (lowest score) first.
    exhaustive:
        True if every valid selection was considered; False if the component was
        too large and ``selections`` holds one greedy (Mattsson–Söderlind) selection.
    """

    equations: list[int]
    candidates: list[int]
    selections: list[StateSelection]
    exhaustive: bool


def lower_equations(result: PantelidesResult) -> list[int]:
    """Equations that were differentiated (``eq_derivative != -1``), sorted."""
    return [e for e, d in enumerate(result.structure.eq_derivative) if d != -1]


def candidate_variables(result: PantelidesResult) -> list[int]:
    """Variables that appear differentiated (``var_derivative != -1``), sorted.

    Candidates outside every component of :func:`state_selections` are states in
    every selection.
    """
    return [v for v, d in enumerate(result.structure.var_derivative) if d != -1]


def state_selections(
    result: PantelidesResult,
    preference: Sequence[float] | Mapping[int, float],
    max_per_component: int = 8,
    *,
    max_subsets: int = 20000,
) -> list[StateSelectionComponent]:
    """Enumerate dummy-derivative state selections, per coupled component.

    A selection demotes a set ``D`` of candidates, as many as there are lower
    equations, such that (1) the lower equations can be perfectly matched to
    ``D`` and (2) ``D`` is closed under derivative within the candidates (no
    state has an algebraic antiderivative).

    Parameters
    ----------
    result:
        Output of :func:`pantelides`.
    preference:
        ``preference[v]`` for every variable of ``result.structure``; lower means
        "rather demote ``v``".
    max_per_component:
        At most this many selections are returned per component.
    max_subsets:
        Components with more closed subsets of the right size than this get a
        single greedy selection (``exhaustive=False``).

    Returns
    -------
    list[StateSelectionComponent]
        Sorted by smallest lower equation.
    """
    structure = result.structure
    var_derivative = structure.var_derivative
    lower = lower_equations(result)
    is_candidate = [d != -1 for d in var_derivative]

    in_lower = [False] * structure.n_vars
    for equation in lower:
        for variable in structure.incidence[equation]:
            in_lower[variable] = True

    # Demotable: appears in a lower equation, and so does every candidate
    # derivative of it (closure could not be met otherwise).
    demotable = [False] * structure.n_vars
    decided = [False] * structure.n_vars
    for start in range(structure.n_vars):
        if not is_candidate[start] or decided[start]:
            continue
        chain = [start]
        while is_candidate[var_derivative[chain[-1]]] and not decided[var_derivative[chain[-1]]]:
            chain.append(var_derivative[chain[-1]])
        top = var_derivative[chain[-1]]
        above_ok = demotable[top] if is_candidate[top] else True
        for variable in reversed(chain):
            above_ok = above_ok and in_lower[variable]
            demotable[variable] = above_ok
            decided[variable] = True

    # Components: lower equations joined to their candidates, and demotable
    # candidates joined to their demotable derivatives (closure couples them).
    parent: dict[tuple[str, int], tuple[str, int]] = {}

    def find(node: tuple[str, int]) -> tuple[str, int]:
        root = node
        while parent[root] != root:
            root = parent[root]
        while parent[node] != root:
            parent[node], node = root, parent[node]
        return root

    def union(first: tuple[str, int], second: tuple[str, int]) -> None:
        a, b = find(first), find(second)
        if a != b:
            parent[max(a, b)] = min(a, b)

    for equation in lower:
        parent[("e", equation)] = ("e", equation)
        for variable in structure.incidence[equation]:
            parent.setdefault(("v", variable), ("v", variable))
            union(("e", equation), ("v", variable))
    for variable in range(structure.n_vars):
        derivative = var_derivative[variable]
        if demotable[variable] and derivative != -1 and demotable[derivative]:
            union(("v", variable), ("v", derivative))

    grouped: dict[tuple[str, int], tuple[list[int], list[int]]] = {}
    for node in sorted(parent):
        kind, index = node
        equations, variables = grouped.setdefault(find(node), ([], []))
        (equations if kind == "e" else variables).append(index)

    components = []
    for equations, variables in sorted(grouped.values(), key=lambda group: group[0][0]):
        candidates = [v for v in variables if is_candidate[v]]
        components.append(
            _select_component(
                structure,
                equations,
                candidates,
                demotable,
                preference,
                max_per_component,
                max_subsets,
            )
        )
    return components


def _select_component(
    structure: Structure,
    equations: list[int],
    candidates: list[int],
    demotable: list[bool],
    preference: Sequence[float] | Mapping[int, float],
    max_per_component: int,
    max_subsets: int,
) -> StateSelectionComponent:
    size = len(equations)
    # Chains of demotable candidates, listed from the highest derivative down:
    # a closed set takes a prefix of each chain.
    chains = []
    for variable in candidates:
        derivative = structure.var_derivative[variable]
        if demotable[variable] and not demotable[derivative]:
            chain = [variable]
            while True:
                below = structure.antiderivative(chain[-1])
                if below == -1 or not demotable[below]:
                    break
                chain.append(below)
            chains.append(chain)

    edge_count = sum(len(structure.incidence[e]) for e in equations)
    if _enumeration_is_small([len(chain) for chain in chains], size, edge_count, max_subsets):
        selections = []
        scored = sorted(
            (_score(demoted, preference), demoted)
            for demoted in (tuple(sorted(subset)) for subset in _closed_subsets(chains, size))
        )
        for score, demoted in scored:
            matching = _perfect_matching(structure, equations, set(demoted))
            if matching is None:
                continue
            selections.append(_selection(candidates, demoted, matching, score))
            if len(selections) >= max_per_component:
                break
        return StateSelectionComponent(equations, candidates, selections, exhaustive=True)

    demoted, matching = _greedy_selection(structure, equations, chains, preference)
    selection = _selection(candidates, tuple(demoted), matching, _score(demoted, preference))
    return StateSelectionComponent(equations, candidates, [selection], exhaustive=False)


def _selection(
    candidates: list[int], demoted: Sequence[int], matching: dict[int, int], score: float
) -> StateSelection:
    demoted_set = set(demoted)
    return StateSelection(
        demoted=sorted(demoted_set),
        states=[v for v in candidates if v not in demoted_set],
        matching=dict(sorted(matching.items())),
        score=score,
    )


def _score(demoted: Sequence[int], preference: Sequence[float] | Mapping[int, float]) -> float:
    # fsum is correctly rounded, so equal sets always get bit-identical scores.
    return math.fsum(preference[v] for v in sorted(demoted))


# Bound on (subsets x matching work) for exhaustive enumeration, so that a
# component with few subsets but thousands of equations goes to the greedy.
_ENUMERATION_WORK = 5_000_000


def _enumeration_is_small(
    chain_lengths: list[int], size: int, edge_count: int, max_subsets: int
) -> bool:
    """Whether the closed subsets of ``size`` members are few enough to try them all."""
    members = sum(chain_lengths)
    if size > members:
        return True  # none at all
    # Cheap lower bounds first: one member from each of ``size`` chains (their
    # tops), or states made of one bottom from each of ``members - size`` chains.
    chains = len(chain_lengths)
    if max(math.comb(chains, size), math.comb(chains, members - size)) > max_subsets:
        return False
    # Taking prefixes of total ``size`` is as common as leaving prefixes of
    # total ``members - size``; count the smaller problem.
    count = _count_closed_subsets(chain_lengths, min(size, members - size), max_subsets)
    return count <= max_subsets and count * (edge_count + size) <= _ENUMERATION_WORK


def _count_closed_subsets(chain_lengths: list[int], size: int, cap: int) -> int:
    """Number of ways to take a prefix of each chain with ``size`` members in total.

    Counts are clipped at ``cap + 1``: only "more than cap" matters.
    """
    ways = [1] + [0] * size
    for length in chain_lengths:
        updated = [0] * (size + 1)
        for total, count in enumerate(ways):
            if count:
                for taken in range(min(length, size - total) + 1):
                    updated[total + taken] = min(cap + 1, updated[total + taken] + count)
        ways = updated
    return ways[size]


def _closed_subsets(chains: list[list[int]], size: int) -> Iterator[list[int]]:
    """Every union of chain prefixes with ``size`` members.

    When more than half the members are taken, the complements (unions of chain
    suffixes) are enumerated instead, which is the smaller search.
    """
    members = sum(len(chain) for chain in chains)
    if 2 * size <= members:
        yield from _prefix_unions(chains, size)
        return
    everything = [variable for chain in chains for variable in chain]
    for left in _prefix_unions([chain[::-1] for chain in chains], members - size):
        left_set = set(left)
        yield [variable for variable in everything if variable not in left_set]


def _prefix_unions(chains: list[list[int]], size: int) -> Iterator[list[int]]:
    """Unions of one prefix per chain with ``size`` members (iterative depth-first search)."""
    capacity = [0] * (len(chains) + 1)  # members available from a position on
    for position in range(len(chains) - 1, -1, -1):
        capacity[position] = capacity[position + 1] + len(chains[position])
    chosen: list[int] = []
    frames: list[tuple[int, int, int]] = []  # (position, needed, taken there)
    position, needed, taken = 0, size, 0
    while True:
        if needed == 0:
            yield list(chosen)
        elif (
            position < len(chains)
            and capacity[position] >= needed
            and taken <= min(len(chains[position]), needed)
        ):
            chosen.extend(chains[position][:taken])
            frames.append((position, needed, taken))
            position, needed, taken = position + 1, needed - taken, 0
            continue
        # Backtrack: undo the last choice and take one more member of that chain.
        if not frames:
            return
        position, needed, taken = frames.pop()
        del chosen[len(chosen) - taken :]
        taken += 1


def _perfect_matching(
    structure: Structure, equations: list[int], allowed: set[int]
) -> dict[int, int] | None:
    """A matching of every equation to an allowed variable, or None (Kuhn's algorithm)."""
    adjacency = {e: sorted(v for v in structure.incidence[e] if v in allowed) for e in equations}
    if any(not variables for variables in adjacency.values()):
        return None
    matched_equation: dict[int, int] = {}
    for root in equations:
        if not _augment_from_equation(root, adjacency, matched_equation):
            return None
    return {equation: variable for variable, equation in matched_equation.items()}


def _augment_from_equation(
    root: int, adjacency: Mapping[int, list[int]], matched_equation: dict[int, int]
) -> bool:
    """Iterative augmenting-path search; updates ``matched_equation`` (variable -> equation)."""
    visited: set[int] = set()
    stack = [(root, 0)]
    path: list[int] = []
    while stack:
        equation, position = stack[-1]
        variables = adjacency[equation]
        if position == len(variables):
            stack.pop()
            if path:
                path.pop()
            continue
        variable = variables[position]
        stack[-1] = (equation, position + 1)
        if variable in visited:
            continue
        visited.add(variable)
        if variable not in matched_equation:
            # Flip the path: each equation on the stack takes the variable after it.
            path.append(variable)
            for (level_equation, _), level_variable in zip(stack, path, strict=True):
                matched_equation[level_variable] = level_equation
            return True
        path.append(variable)
        stack.append((matched_equation[variable], 0))
    return False


def _greedy_selection(
    structure: Structure,
    equations: list[int],
    chains: list[list[int]],
    preference: Sequence[float] | Mapping[int, float],
) -> tuple[list[int], dict[int, int]]:
    """One selection by Mattsson–Söderlind levels, each level a min-preference basis.

    Level 1 holds the lower equations whose derivative is not differentiated and
    the chain tops; level k + 1 the equations whose derivative is at level k and
    the antiderivatives of the variables demoted at level k, which keeps ``D``
    closed. At each level, variables are tried by increasing preference and kept
    if the matching can grow (greedy is optimal on this transversal matroid).
    """
    level_of: dict[int, int] = {}
    for equation in equations:
        level, current = 0, equation
        while structure.eq_derivative[current] != -1:
            current = structure.eq_derivative[current]
            level += 1
        level_of[equation] = level
    by_level: dict[int, list[int]] = {}
    for equation in equations:
        by_level.setdefault(level_of[equation], []).append(equation)
    chain_member = {variable for chain in chains for variable in chain}

    demoted: list[int] = []
    matching: dict[int, int] = {}
    level_candidates = [chain[0] for chain in chains]
    for level in range(1, max(by_level, default=0) + 1):
        level_equations = set(by_level.get(level, []))
        # Equations of this level in which each candidate of this level appears.
        candidate_set = set(level_candidates)
        equations_of: dict[int, list[int]] = {v: [] for v in level_candidates}
        for equation in sorted(level_equations):
            for variable in sorted(structure.incidence[equation] & candidate_set):
                equations_of[variable].append(equation)
        matched_variable: dict[int, int] = {}  # equation -> variable
        dead: set[int] = set()  # equations whose matching can no longer change
        chosen = []
        for variable in sorted(level_candidates, key=lambda v: (preference[v], v)):
            if len(matched_variable) == len(level_equations):
                break
            if _augment_from_variable(variable, equations_of, matched_variable, dead):
                chosen.append(variable)
        if len(matched_variable) != len(level_equations):
            raise RuntimeError(f"dummy-derivative selection failed at level {level}; this is a bug")
        matching.update(matched_variable)
        demoted.extend(chosen)
        level_candidates = [
            structure.antiderivative(v)
            for v in chosen
            if structure.antiderivative(v) in chain_member
        ]
    return sorted(demoted), matching


def _augment_from_variable(
    root: int,
    equations_of: Mapping[int, list[int]],
    matched_variable: dict[int, int],
    dead: set[int],
) -> bool:
    """Grow the matching from an unmatched variable (breadth-first); mark dead regions.

    A failed search reaches only matched equations whose matched variables reach
    only such equations again; no later augmenting path can leave that region,
    so it is skipped from then on (which keeps the greedy near-linear).
    """
    reached_through: dict[int, int] = {}  # equation -> variable it was reached from
    matched_in: dict[int, int] = {}  # variable on the search -> its matched equation
    queue = deque([root])
    while queue:
        variable = queue.popleft()
        for equation in equations_of[variable]:
            if equation in reached_through or equation in dead:
                continue
            reached_through[equation] = variable
            if equation not in matched_variable:
                # Flip the path back to the root.
                while True:
                    source = reached_through[equation]
                    matched_variable[equation] = source
                    if source == root:
                        return True
                    equation = matched_in[source]
            next_variable = matched_variable[equation]
            matched_in[next_variable] = equation
            queue.append(next_variable)
    dead.update(reached_through)
    return False
