"""Integer incidence structure of a DAE, maximum matching and Dulmage–Mendelsohn.

Every structural pass of the compiler (Pantelides, state selection, sorting,
tearing) works on the :class:`Structure` defined here: equations and variables
are plain integers, and a derivative ``der(x)`` is a variable of its own, linked
to ``x`` by ``var_derivative``. No sympy is used in this module.

The Dulmage–Mendelsohn decomposition is what turns "the system is unbalanced"
or "the system is structurally singular" into an exact list of the surplus
equations or the undetermined variables.
"""

from __future__ import annotations

import sys
from collections import deque
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field

import networkx as nx
from networkx.algorithms import bipartite

__all__ = [
    "DMDecomposition",
    "Structure",
    "check_structural_regularity",
    "dulmage_mendelsohn",
    "maximum_matching",
]


@dataclass
class Structure:
    """Incidence of a DAE: equations x variables, with derivative links.

    Attributes
    ----------
    n_vars:
        Number of variables; variables are ``0 .. n_vars - 1``.
    incidence:
        ``incidence[e]`` is the set of variables appearing in equation ``e``.
    var_derivative:
        ``var_derivative[v]`` is the index of the variable ``der(v)``, or -1.
    eq_derivative:
        ``eq_derivative[e]`` is the index of the equation ``d/dt(e)``, or -1.

    Notes
    -----
    Change the derivative links through :meth:`add_derivative_variable` and
    :meth:`differentiate_equation`; they keep the inverse maps used by
    :meth:`antiderivative` up to date. After editing ``var_derivative`` or
    ``eq_derivative`` by hand, call :meth:`refresh_links`.
    """

    n_vars: int
    incidence: list[set[int]]
    var_derivative: list[int]
    eq_derivative: list[int]
    _var_antiderivative: list[int] = field(init=False, repr=False, compare=False)
    _eq_antiderivative: list[int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if len(self.var_derivative) != self.n_vars:
            raise ValueError(
                f"var_derivative has {len(self.var_derivative)} entries for {self.n_vars} variables"
            )
        if len(self.eq_derivative) != len(self.incidence):
            raise ValueError(
                f"eq_derivative has {len(self.eq_derivative)} entries "
                f"for {len(self.incidence)} equations"
            )
        self.refresh_links()

    # ------------------------------------------------------------------ construction

    @classmethod
    def from_incidence(
        cls,
        incidence: Iterable[Iterable[int]],
        n_vars: int,
        derivatives: Iterable[tuple[int, int]] = (),
    ) -> Structure:
        """A structure of original (undifferentiated) equations.

        Parameters
        ----------
        incidence:
            Variables of each equation.
        n_vars:
            Number of variables.
        derivatives:
            Pairs ``(variable, its derivative)``.
        """
        var_derivative = [-1] * n_vars
        for variable, derivative in derivatives:
            var_derivative[variable] = derivative
        sets = [set(variables) for variables in incidence]
        return cls(n_vars, sets, var_derivative, [-1] * len(sets))

    def refresh_links(self) -> None:
        """Rebuild the inverse derivative maps (and check the links are injective)."""
        self._var_antiderivative = _inverse_links(self.var_derivative, "variable")
        self._eq_antiderivative = _inverse_links(self.eq_derivative, "equation")

    def copy(self) -> Structure:
        """An independent copy (the incidence sets are copied too)."""
        return Structure(
            self.n_vars,
            [set(variables) for variables in self.incidence],
            list(self.var_derivative),
            list(self.eq_derivative),
        )

    # ------------------------------------------------------------------ queries

    @property
    def n_equations(self) -> int:
        """Number of equations."""
        return len(self.incidence)

    def antiderivative(self, variable: int) -> int:
        """The variable whose derivative is ``variable``, or -1."""
        return self._var_antiderivative[variable]

    def equation_antiderivative(self, equation: int) -> int:
        """The equation whose time derivative is ``equation``, or -1."""
        return self._eq_antiderivative[equation]

    def base_variable(self, variable: int) -> int:
        """Follow antiderivatives to the root: ``x`` for ``der(der(x))``."""
        while self._var_antiderivative[variable] != -1:
            variable = self._var_antiderivative[variable]
        return variable

    def base_equation(self, equation: int) -> int:
        """Follow equation antiderivatives to the equation that was never differentiated into."""
        while self._eq_antiderivative[equation] != -1:
            equation = self._eq_antiderivative[equation]
        return equation

    def derivative_order(self, variable: int) -> int:
        """How many times the base variable is differentiated to give ``variable``."""
        order = 0
        while self._var_antiderivative[variable] != -1:
            variable = self._var_antiderivative[variable]
            order += 1
        return order

    def base_variables(self) -> list[int]:
        """``base_variable(v)`` for every variable, in linear time."""
        base = list(range(self.n_vars))
        # Roots first, then walk each chain upwards, so every chain is visited once.
        for root in range(self.n_vars):
            if self._var_antiderivative[root] != -1:
                continue
            variable = self.var_derivative[root]
            while variable != -1:
                base[variable] = root
                variable = self.var_derivative[variable]
        return base

    def is_highest_order(self, variable: int) -> bool:
        """True if ``der(variable)`` is not a variable of the structure."""
        return self.var_derivative[variable] == -1

    def highest_order_variables(self) -> list[int]:
        """Variables without a derivative, sorted."""
        return [v for v in range(self.n_vars) if self.var_derivative[v] == -1]

    def highest_order_equations(self) -> list[int]:
        """Equations that were not differentiated, sorted."""
        return [e for e in range(self.n_equations) if self.eq_derivative[e] == -1]

    # ------------------------------------------------------------------ extension

    def add_derivative_variable(self, variable: int) -> int:
        """Index of ``der(variable)``, appended as a new variable if it does not exist yet."""
        existing = self.var_derivative[variable]
        if existing != -1:
            return existing
        derivative = self.n_vars
        self.n_vars += 1
        self.var_derivative.append(-1)
        self._var_antiderivative.append(variable)
        self.var_derivative[variable] = derivative
        return derivative

    def differentiate_equation(self, equation: int) -> int:
        """Append ``d/dt(equation)`` and return its index.

        Its structural incidence is ``inc(e) ∪ {der(v) for v in inc(e)}``; missing
        derivative variables are created, in increasing order of ``v``.
        """
        if self.eq_derivative[equation] != -1:
            raise ValueError(f"equation {equation} is already differentiated")
        variables = sorted(self.incidence[equation])
        derivative_incidence = set(variables)
        for variable in variables:
            derivative_incidence.add(self.add_derivative_variable(variable))
        new_equation = self.n_equations
        self.incidence.append(derivative_incidence)
        self.eq_derivative.append(-1)
        self._eq_antiderivative.append(equation)
        self.eq_derivative[equation] = new_equation
        return new_equation

    def check(self) -> None:
        """Raise ``ValueError`` if indices are out of range or links are inconsistent."""
        if len(self.var_derivative) != self.n_vars or len(self.eq_derivative) != self.n_equations:
            raise ValueError("link lists do not match the numbers of variables and equations")
        for equation, variables in enumerate(self.incidence):
            for variable in variables:
                if not 0 <= variable < self.n_vars:
                    raise ValueError(f"equation {equation} uses unknown variable {variable}")
        for kind, links, size in (
            ("variable", self.var_derivative, self.n_vars),
            ("equation", self.eq_derivative, self.n_equations),
        ):
            for item, derivative in enumerate(links):
                if derivative != -1 and not 0 <= derivative < size:
                    raise ValueError(f"{kind} {item} has out-of-range derivative {derivative}")
                if derivative == item:
                    raise ValueError(f"{kind} {item} is its own derivative")
        if _inverse_links(self.var_derivative, "variable") != self._var_antiderivative:
            raise ValueError("variable antiderivative map is stale: call refresh_links()")
        if _inverse_links(self.eq_derivative, "equation") != self._eq_antiderivative:
            raise ValueError("equation antiderivative map is stale: call refresh_links()")
        # A cycle of derivative links would make base_variable loop forever.
        for start in range(self.n_vars):
            steps, variable = 0, start
            while variable != -1:
                variable = self.var_derivative[variable]
                steps += 1
                if steps > self.n_vars:
                    raise ValueError(f"variable {start} is on a cycle of derivative links")


def _inverse_links(links: Sequence[int], kind: str) -> list[int]:
    inverse = [-1] * len(links)
    for item, derivative in enumerate(links):
        if derivative == -1:
            continue
        if not 0 <= derivative < len(links):
            raise ValueError(f"{kind} {item} has out-of-range derivative {derivative}")
        if inverse[derivative] != -1:
            raise ValueError(
                f"{kind} {derivative} is the derivative of both {inverse[derivative]} and {item}"
            )
        inverse[derivative] = item
    return inverse


# ---------------------------------------------------------------------- matching


@contextmanager
def _recursion_limit(depth: int) -> Iterator[None]:
    """Raise the recursion limit for networkx's recursive Hopcroft–Karp search.

    Its depth-first search recurses once per step of an augmenting path, and
    paths can be as long as the graph (a chain of 10^4 equations overflows the
    default limit of 1000). Python 3.11+ does not use the C stack for these calls.
    """
    previous = sys.getrecursionlimit()
    if depth > previous:
        sys.setrecursionlimit(depth)
    try:
        yield
    finally:
        sys.setrecursionlimit(previous)


def maximum_matching(
    incidence: Sequence[Iterable[int]],
    n_vars: int,
    eligible_vars: Iterable[int] | None = None,
    *,
    equations: Iterable[int] | None = None,
) -> dict[int, int]:
    """A maximum matching of equations to variables (Hopcroft–Karp).

    Parameters
    ----------
    incidence:
        ``incidence[e]``: the variables of equation ``e``.
    n_vars:
        Number of variables (indices ``0 .. n_vars - 1``).
    eligible_vars:
        If given, only these variables may be matched.
    equations:
        If given, only these equations take part (default: all).

    Returns
    -------
    dict[int, int]
        Equation -> variable, for the matched equations. The same input always
        gives the same matching: nodes and edges are added in sorted order.
    """
    equation_list = sorted(set(range(len(incidence)) if equations is None else equations))
    eligible = None if eligible_vars is None else set(eligible_vars)
    offset = len(incidence)  # variable v is node offset + v
    graph = nx.Graph()
    graph.add_nodes_from(equation_list)
    edges = []
    variable_nodes = set()
    for equation in equation_list:
        for variable in sorted(incidence[equation]):
            if not 0 <= variable < n_vars:
                raise ValueError(f"equation {equation} uses unknown variable {variable}")
            if eligible is not None and variable not in eligible:
                continue
            edges.append((equation, offset + variable))
            variable_nodes.add(offset + variable)
    graph.add_nodes_from(sorted(variable_nodes))
    graph.add_edges_from(edges)
    with _recursion_limit(2 * graph.number_of_nodes() + 1000):
        matched = bipartite.maximum_matching(graph, top_nodes=equation_list)
    return {
        equation: matched[equation] - offset for equation in equation_list if equation in matched
    }


# ---------------------------------------------------------------------- Dulmage–Mendelsohn


@dataclass
class DMDecomposition:
    """Coarse Dulmage–Mendelsohn decomposition of a bipartite equation x variable graph.

    All lists are sorted. The three parts partition the equations and the
    variables considered; they do not depend on which maximum matching was found.

    Attributes
    ----------
    overdetermined_equations, overdetermined_variables:
        Equations reachable from an unmatched equation by alternating paths
        (equation -> incident variable -> its matched equation), and the
        variables met. There are more such equations than variables: any
        ``len(unmatched_equations)`` of them can be called surplus.
    underdetermined_equations, underdetermined_variables:
        Variables reachable from an unmatched variable by alternating paths
        (variable -> incident equation -> its matched variable), and the
        equations met. There are more such variables than equations.
    wellposed_equations, wellposed_variables:
        The rest; the matching restricted to them is perfect.
    unmatched_equations, unmatched_variables:
        Left unmatched by the maximum matching (these do depend on the matching).
    matching:
        The maximum matching used, equation -> variable.
    """

    overdetermined_equations: list[int]
    overdetermined_variables: list[int]
    underdetermined_equations: list[int]
    underdetermined_variables: list[int]
    wellposed_equations: list[int]
    wellposed_variables: list[int]
    unmatched_equations: list[int]
    unmatched_variables: list[int]
    matching: dict[int, int]

    @property
    def is_perfect(self) -> bool:
        """True if every equation and every variable is matched."""
        return not self.unmatched_equations and not self.unmatched_variables

    @property
    def structural_rank(self) -> int:
        """Size of a maximum matching."""
        return len(self.matching)


def dulmage_mendelsohn(
    incidence: Sequence[Iterable[int]],
    n_vars: int,
    variables: Iterable[int] | None = None,
    *,
    equations: Iterable[int] | None = None,
) -> DMDecomposition:
    """Coarse Dulmage–Mendelsohn decomposition of equations x variables.

    Parameters
    ----------
    incidence:
        ``incidence[e]``: the variables of equation ``e``.
    n_vars:
        Number of variables.
    variables:
        The variables that count as unknowns (default: all). Others are ignored.
    equations:
        The equations considered (default: all).

    Returns
    -------
    DMDecomposition
        Over-, under- and well-determined parts, in the original indices.
    """
    equation_list = sorted(set(range(len(incidence)) if equations is None else equations))
    variable_set = set(range(n_vars)) if variables is None else set(variables)
    matching = maximum_matching(incidence, n_vars, variable_set, equations=equation_list)
    matched_equation = {variable: equation for equation, variable in matching.items()}

    # Both adjacencies, restricted to the subgraph considered.
    variables_of = {e: [v for v in incidence[e] if v in variable_set] for e in equation_list}
    equations_of: dict[int, list[int]] = {variable: [] for variable in variable_set}
    for equation in equation_list:
        for variable in variables_of[equation]:
            equations_of[variable].append(equation)

    unmatched_equations = [e for e in equation_list if e not in matching]
    unmatched_variables = sorted(v for v in variable_set if v not in matched_equation)
    over_equations, over_variables = _alternating_reach(
        unmatched_equations, variables_of, matched_equation
    )
    under_variables, under_equations = _alternating_reach(
        unmatched_variables, equations_of, matching
    )

    wellposed_equations = [
        e for e in equation_list if e not in over_equations and e not in under_equations
    ]
    wellposed_variables = sorted(variable_set - over_variables - under_variables)
    return DMDecomposition(
        overdetermined_equations=sorted(over_equations),
        overdetermined_variables=sorted(over_variables),
        underdetermined_equations=sorted(under_equations),
        underdetermined_variables=sorted(under_variables),
        wellposed_equations=wellposed_equations,
        wellposed_variables=wellposed_variables,
        unmatched_equations=unmatched_equations,
        unmatched_variables=unmatched_variables,
        matching=matching,
    )


def _alternating_reach(
    start: list[int], neighbours: dict[int, list[int]], partner: dict[int, int]
) -> tuple[set[int], set[int]]:
    """The nodes reached from ``start`` along alternating paths of a maximum matching.

    From the unmatched nodes ``start`` of one side, every neighbour on the other
    side is reached, and from it its ``partner`` in the matching: from unmatched
    equations this is the over-determined part, from unmatched variables the
    under-determined part.

    Returns
    -------
    (nodes of ``start``'s side, nodes of the other side)
    """
    near, far = set(start), set()
    queue = deque(start)
    while queue:
        node = queue.popleft()
        for other in neighbours[node]:
            if other in far:
                continue
            far.add(other)
            # Every node met is matched, or the matching would not be maximum.
            following = partner[other]
            if following not in near:
                near.add(following)
                queue.append(following)
    return near, far


def check_structural_regularity(structure: Structure) -> DMDecomposition | None:
    """Check that Pantelides will terminate on ``structure``.

    Each variable is merged with all its derivatives (into its base variable) and
    the equations that are not derivatives of other equations are matched to the
    base variables. Pantelides terminates if and only if this matching is perfect.

    Returns
    -------
    DMDecomposition or None
        None if the matching is perfect; otherwise the decomposition, in terms of
        the original equation indices and the base variable indices.
    """
    base = structure.base_variables()
    merged = [{base[variable] for variable in variables} for variables in structure.incidence]
    base_equations = [
        e for e in range(structure.n_equations) if structure.equation_antiderivative(e) == -1
    ]
    base_variable_set = [v for v in range(structure.n_vars) if base[v] == v]
    decomposition = dulmage_mendelsohn(
        merged, structure.n_vars, base_variable_set, equations=base_equations
    )
    return None if decomposition.is_perfect else decomposition
