"""Pantelides' algorithm: which equations to differentiate, and how often.

Works on the integer :class:`~acausal.compile.structure.Structure` only.
Pantelides (1988) differentiates equations until the highest-order equations can
be matched to the highest-order variables; the result also gives the structural
index. :mod:`acausal.compile.state_selection` then chooses the states from the
differentiated variables.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from acausal.compile.structure import (
    DMDecomposition,
    Structure,
    check_structural_regularity,
    maximum_matching,
)
from acausal.errors import SingularSystemError

__all__ = [
    "PantelidesResult",
    "StructurallySingular",
    "algebraic_variables",
    "pantelides",
    "structural_index",
]


class StructurallySingular(SingularSystemError):
    """The DAE has no perfect matching of equations to variables (with derivatives merged).

    Attributes
    ----------
    decomposition:
        Dulmage–Mendelsohn decomposition in terms of the original equation
        indices and the base variable indices: ``overdetermined_equations``
        holds the surplus equations, ``underdetermined_variables`` the
        variables that no equation determines.
    """

    def __init__(self, decomposition: DMDecomposition):
        self.decomposition = decomposition
        surplus = len(decomposition.unmatched_equations)
        missing = len(decomposition.unmatched_variables)
        message = (
            f"structurally singular: {surplus} equation(s) too many among "
            f"{len(decomposition.overdetermined_equations)} over-determined equation(s), "
            f"{missing} variable(s) undetermined among "
            f"{len(decomposition.underdetermined_variables)} under-determined variable(s)"
        )
        super().__init__(
            message,
            details={
                "overdetermined_equations": decomposition.overdetermined_equations,
                "overdetermined_variables": decomposition.overdetermined_variables,
                "underdetermined_equations": decomposition.underdetermined_equations,
                "underdetermined_variables": decomposition.underdetermined_variables,
            },
        )


@dataclass
class PantelidesResult:
    """Outcome of :func:`pantelides`.

    Attributes
    ----------
    structure:
        The extended structure: the original equations and variables keep their
        indices; derivative equations and variables are appended after them.
    assignment:
        Highest-order variable -> equation: a perfect matching of the
        highest-order equations (``eq_derivative == -1``) to the highest-order
        variables (``var_derivative == -1``).
    differentiations:
        For each original equation, how many times it is differentiated (the
        length of its ``eq_derivative`` chain).
    derivative_equations:
        ``(new_equation, equation_it_is_the_derivative_of)`` in creation order;
        the parent always exists before the child.
    new_variables:
        ``(new_variable, variable_it_is_the_derivative_of)`` in creation order.
    original_equation_count, original_variable_count:
        Sizes of the structure given to :func:`pantelides`.
    """

    structure: Structure
    assignment: dict[int, int]
    differentiations: list[int]
    derivative_equations: list[tuple[int, int]]
    new_variables: list[tuple[int, int]]
    original_equation_count: int
    original_variable_count: int


def pantelides(structure: Structure) -> PantelidesResult:
    """Pantelides' algorithm on an integer structure.

    For each highest-order equation an augmenting path is searched over the
    highest-order variables. When none exists, the coloured equations form a
    structurally singular subset: each is differentiated, the coloured
    variables get derivatives, the derivatives take over the assignment, and the
    search is repeated from the derivative of the equation.

    Parameters
    ----------
    structure:
        The DAE; it is not modified.

    Returns
    -------
    PantelidesResult

    Raises
    ------
    StructurallySingular
        If the equations cannot be matched to the base variables (each variable
        merged with its derivatives); Pantelides would not terminate.

    Notes
    -----
    The assignment is warm-started with a Hopcroft–Karp maximum matching of the
    highest-order part, so only the equations it leaves unmatched start a
    Pantelides search, and the searches are breadth-first; this keeps large
    models near-linear. The tests check that the differentiation counts equal
    those of the textbook (cold-start, depth-first) algorithm.
    """
    decomposition = check_structural_regularity(structure)
    if decomposition is not None:
        raise StructurallySingular(decomposition)

    work = structure.copy()
    original_equation_count = work.n_equations
    original_variable_count = work.n_vars
    sorted_incidence = [sorted(variables) for variables in work.incidence]

    # Defensive bound on how often one equation may be differentiated; the
    # regularity check above already guarantees termination. Pryce's canonical
    # offsets are at most (n - 1) * max_order; leave a wide margin above that.
    max_order = max((work.derivative_order(v) for v in range(work.n_vars)), default=0)
    base_equation_count = sum(
        1 for e in range(work.n_equations) if work.equation_antiderivative(e) == -1
    )
    max_differentiations = 2 * (base_equation_count + 1) * (max_order + 1)
    chain_length = [0] * work.n_equations  # differentiations from the base equation

    assigned_equation = [-1] * work.n_vars  # variable -> equation
    highest_equations = work.highest_order_equations()
    warm_start = maximum_matching(
        work.incidence,
        work.n_vars,
        work.highest_order_variables(),
        equations=highest_equations,
    )
    for equation, variable in warm_start.items():
        assigned_equation[variable] = equation

    # Breadth-first search state, indexed by variable and equation; valid where marked.
    variable_mark = [0] * work.n_vars
    stamp = 0
    reached_from = [-1] * work.n_vars  # variable -> equation it was reached from
    reached_through = [-1] * work.n_equations  # equation -> variable it was reached through
    derivative_equations: list[tuple[int, int]] = []
    new_variables: list[tuple[int, int]] = []

    def record_new_variables(first_new: int) -> None:
        for variable in range(first_new, work.n_vars):
            new_variables.append((variable, work.antiderivative(variable)))
            assigned_equation.append(-1)
            variable_mark.append(0)
            reached_from.append(-1)

    def augment(root: int) -> tuple[bool, list[int], list[int]]:
        """Search an augmenting path from ``root``; on failure return what was coloured.

        Breadth-first, so the path ends at the nearest free variable: a depth-first
        search can wander down a long matched chain first, which made chains of
        rigidly joined bodies quadratic.
        """
        nonlocal stamp
        stamp += 1
        coloured_equations = [root]
        coloured_variables: list[int] = []
        reached_through[root] = -1
        queue = deque([root])
        while queue:
            equation = queue.popleft()
            for variable in sorted_incidence[equation]:
                if work.var_derivative[variable] != -1 or variable_mark[variable] == stamp:
                    continue
                if assigned_equation[variable] == -1:
                    # Flip the path back to the root.
                    while variable != -1:
                        previous = reached_through[equation]
                        assigned_equation[variable] = equation
                        variable = previous
                        if variable != -1:
                            equation = reached_from[variable]
                    return True, coloured_equations, coloured_variables
                variable_mark[variable] = stamp
                coloured_variables.append(variable)
                reached_from[variable] = equation
                next_equation = assigned_equation[variable]
                reached_through[next_equation] = variable
                coloured_equations.append(next_equation)
                queue.append(next_equation)
        return False, coloured_equations, coloured_variables

    pending = [e for e in highest_equations if e not in warm_start]
    for start in pending:
        equation = start
        while True:
            found, coloured_equations, coloured_variables = augment(equation)
            if found:
                break
            first_new = work.n_vars
            for variable in sorted(coloured_variables):
                work.add_derivative_variable(variable)
            record_new_variables(first_new)
            for coloured in sorted(coloured_equations):
                first_new = work.n_vars
                derivative = work.differentiate_equation(coloured)
                record_new_variables(first_new)
                sorted_incidence.append(sorted(work.incidence[derivative]))
                reached_through.append(-1)
                chain_length.append(chain_length[coloured] + 1)
                if chain_length[derivative] > max_differentiations:
                    raise RuntimeError(
                        f"Pantelides differentiated equation {work.base_equation(coloured)} "
                        f"more than {max_differentiations} times; this is a bug"
                    )
                derivative_equations.append((derivative, coloured))
            # The derivatives inherit the assignment one level up.
            for variable in coloured_variables:
                assigned_equation[work.var_derivative[variable]] = work.eq_derivative[
                    assigned_equation[variable]
                ]
            equation = work.eq_derivative[equation]

    assignment = {
        variable: assigned_equation[variable]
        for variable in range(work.n_vars)
        if work.var_derivative[variable] == -1
    }
    differentiations = []
    for equation in range(original_equation_count):
        count, current = 0, work.eq_derivative[equation]
        while current != -1:
            count += 1
            current = work.eq_derivative[current]
        differentiations.append(count)
    return PantelidesResult(
        structure=work,
        assignment=assignment,
        differentiations=differentiations,
        derivative_equations=derivative_equations,
        new_variables=new_variables,
        original_equation_count=original_equation_count,
        original_variable_count=original_variable_count,
    )


def algebraic_variables(result: PantelidesResult) -> list[int]:
    """Original variables that were never differentiated in the model (sorted).

    A variable counts as algebraic if it is not a derivative and had no
    derivative before Pantelides (its derivative, if any, was created by it).
    """
    structure = result.structure
    limit = result.original_variable_count
    return [
        v
        for v in range(limit)
        if structure.antiderivative(v) == -1
        and (structure.var_derivative[v] == -1 or structure.var_derivative[v] >= limit)
    ]


def structural_index(result: PantelidesResult, has_algebraic: bool | None = None) -> int:
    """The structural (differentiation) index reported to the user.

    Parameters
    ----------
    result:
        Output of :func:`pantelides`.
    has_algebraic:
        Whether the system has algebraic variables; computed with
        :func:`algebraic_variables` if not given.

    Returns
    -------
    int
        ``1 + max(differentiations)`` if any equation was differentiated, else 1
        if there are algebraic variables, else 0 (an explicit ODE).
    """
    if any(result.differentiations):
        return 1 + max(result.differentiations)
    if has_algebraic is None:
        has_algebraic = bool(algebraic_variables(result))
    return 1 if has_algebraic else 0
