"""Integer incidence structure, maximum matching and Dulmage–Mendelsohn decomposition."""

from __future__ import annotations

import itertools
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from acausal.compile.structure import (
    Structure,
    check_structural_regularity,
    dulmage_mendelsohn,
    maximum_matching,
)


def named(equations: list[list[str]], derivatives: dict[str, str]) -> tuple[Structure, dict]:
    """A structure from variable names per equation; ``derivatives`` maps x to der(x)."""
    index: dict[str, int] = {}
    for name in [*derivatives, *derivatives.values()] + [n for e in equations for n in e]:
        index.setdefault(name, len(index))
    structure = Structure.from_incidence(
        [{index[n] for n in equation} for equation in equations],
        len(index),
        [(index[a], index[b]) for a, b in derivatives.items()],
    )
    return structure, index


@st.composite
def bipartite_graphs(draw, max_equations=7, max_variables=7):
    n_equations = draw(st.integers(0, max_equations))
    n_vars = draw(st.integers(0, max_variables))
    incidence = [
        draw(st.sets(st.integers(0, n_vars - 1), max_size=n_vars)) if n_vars else set()
        for _ in range(n_equations)
    ]
    return incidence, n_vars


def brute_force_matching_size(incidence, n_vars, variables=None) -> int:
    allowed = set(range(n_vars)) if variables is None else set(variables)
    equations = list(range(len(incidence)))
    for size in range(min(len(equations), len(allowed)), 0, -1):
        for chosen in itertools.combinations(equations, size):
            for assigned in itertools.permutations(sorted(allowed), size):
                if all(v in incidence[e] for e, v in zip(chosen, assigned, strict=True)):
                    return size
    return 0


# ---------------------------------------------------------------------- Structure


def test_derivative_helpers_follow_chains():
    # x -> der(x) -> der(der(x)); y has no derivative.
    structure, index = named([["x", "y"], ["ddx", "y"]], {"x": "dx", "dx": "ddx"})
    x, dx, ddx, y = index["x"], index["dx"], index["ddx"], index["y"]
    assert structure.antiderivative(ddx) == dx
    assert structure.antiderivative(x) == -1
    assert structure.base_variable(ddx) == x
    assert structure.base_variable(y) == y
    assert [structure.derivative_order(v) for v in (x, dx, ddx, y)] == [0, 1, 2, 0]
    assert structure.base_variables() == [structure.base_variable(v) for v in range(4)]
    assert structure.highest_order_variables() == sorted([ddx, y])
    assert structure.n_equations == 2


def test_copy_is_independent():
    structure, _ = named([["x", "y"]], {"x": "dx"})  # x = 0, dx = 1, y = 2
    duplicate = structure.copy()
    duplicate.incidence[0].add(1)
    duplicate.add_derivative_variable(2)
    assert structure.incidence[0] == {0, 2}
    assert structure.n_vars == 3 and structure.var_derivative == [1, -1, -1]
    assert duplicate.n_vars == 4 and duplicate.antiderivative(3) == 2
    assert structure == named([["x", "y"]], {"x": "dx"})[0]


def test_differentiate_equation_appends_incidence_and_missing_derivatives():
    structure, index = named([["x", "y"], ["dx"]], {"x": "dx"})
    x, dx, y = index["x"], index["dx"], index["y"]
    derivative = structure.differentiate_equation(0)
    assert derivative == 2
    dy = 3  # created, appended after the existing variables
    assert structure.n_vars == 4
    assert structure.var_derivative[y] == dy
    assert structure.antiderivative(dy) == y
    assert structure.incidence[derivative] == {x, y, dx, dy}
    assert structure.eq_derivative == [derivative, -1, -1]
    assert structure.equation_antiderivative(derivative) == 0
    assert structure.base_equation(derivative) == 0
    assert structure.highest_order_equations() == [1, 2]
    structure.check()
    with pytest.raises(ValueError, match="already differentiated"):
        structure.differentiate_equation(0)


def test_inconsistent_links_are_rejected():
    with pytest.raises(ValueError, match="derivative of both"):
        Structure(3, [{0}], [2, 2, -1], [-1])
    with pytest.raises(ValueError, match="entries"):
        Structure(3, [{0}], [-1, -1], [-1])
    structure = Structure(2, [{0}, {1}], [-1, -1], [-1, -1])
    structure.var_derivative[0] = 1  # edited by hand: the inverse map is stale
    with pytest.raises(ValueError, match="stale"):
        structure.check()
    structure.refresh_links()
    structure.check()
    assert structure.antiderivative(1) == 0
    cyclic = Structure(2, [{0}], [1, 0], [-1])
    with pytest.raises(ValueError, match="cycle"):
        cyclic.check()


# ---------------------------------------------------------------------- matching


def test_maximum_matching_respects_eligible_variables_and_equations():
    incidence = [{0, 1}, {0}, {1, 2}]
    full = maximum_matching(incidence, 3)
    assert len(full) == 3 and full[1] == 0 and full[0] == 1 and full[2] == 2
    restricted = maximum_matching(incidence, 3, eligible_vars={0, 2})
    assert len(restricted) == 2 and set(restricted.values()) == {0, 2}
    subset = maximum_matching(incidence, 3, equations=[0, 2])
    assert set(subset) == {0, 2}
    with pytest.raises(ValueError, match="unknown variable"):
        maximum_matching([{5}], 3)


@settings(max_examples=150, deadline=None)
@given(bipartite_graphs(max_equations=5, max_variables=5), st.data())
def test_maximum_matching_is_valid_maximum_and_deterministic(graph, data):
    incidence, n_vars = graph
    eligible = data.draw(st.none() | st.sets(st.integers(0, max(n_vars - 1, 0)), max_size=n_vars))
    matching = maximum_matching(incidence, n_vars, eligible)
    allowed = set(range(n_vars)) if eligible is None else eligible & set(range(n_vars))
    assert len(set(matching.values())) == len(matching)
    for equation, variable in matching.items():
        assert variable in incidence[equation] and variable in allowed
    assert len(matching) == brute_force_matching_size(incidence, n_vars, allowed)
    assert maximum_matching(incidence, n_vars, eligible) == matching


def test_maximum_matching_handles_long_augmenting_paths():
    # A 20000-long chain whose natural order makes Hopcroft–Karp recurse deeply.
    n = 20000
    incidence = [({i + 1} if i + 1 < n else set()) | {i} for i in range(n)]
    start = time.perf_counter()
    matching = maximum_matching(incidence, n)
    assert len(matching) == n
    assert time.perf_counter() - start < 5


# ---------------------------------------------------------------------- Dulmage–Mendelsohn


def test_dulmage_mendelsohn_names_surplus_equations_and_free_variables():
    # a = 0, b = ... : e0 {a}, e1 {a} over-determine a; e2 {a, b} is well posed;
    # e3 {b, c, d} cannot determine both c and d; u appears nowhere.
    a, b, c, d, u = range(5)
    incidence = [{a}, {a}, {a, b}, {b, c, d}]
    dm = dulmage_mendelsohn(incidence, 5)
    assert dm.overdetermined_equations == [0, 1]
    assert dm.overdetermined_variables == [a]
    assert dm.wellposed_equations == [2]
    assert dm.wellposed_variables == [b]
    assert dm.underdetermined_equations == [3]
    assert dm.underdetermined_variables == [c, d, u]
    assert len(dm.unmatched_equations) == 1 and dm.unmatched_equations[0] in (0, 1)
    assert len(dm.unmatched_variables) == 2 and u in dm.unmatched_variables
    assert not dm.is_perfect and dm.structural_rank == 3


def test_dulmage_mendelsohn_restricted_to_a_variable_subset():
    # With b known, e2 {a, b} joins the over-determined part of a.
    incidence = [{0}, {0, 1}, {0, 1}]
    dm = dulmage_mendelsohn(incidence, 2, variables=[0])
    assert dm.overdetermined_equations == [0, 1, 2]
    assert dm.overdetermined_variables == [0]
    assert dm.underdetermined_variables == [] and dm.wellposed_equations == []
    square = dulmage_mendelsohn(incidence, 2, equations=[0, 1])
    assert square.is_perfect and square.wellposed_equations == [0, 1]


@settings(max_examples=200, deadline=None)
@given(bipartite_graphs(), st.randoms(use_true_random=False))
def test_dulmage_mendelsohn_parts_are_canonical(graph, random):
    incidence, n_vars = graph
    dm = dulmage_mendelsohn(incidence, n_vars)
    equations = set(range(len(incidence)))
    variables = set(range(n_vars))
    over_e, under_e, well_e = (
        set(dm.overdetermined_equations),
        set(dm.underdetermined_equations),
        set(dm.wellposed_equations),
    )
    over_v, under_v, well_v = (
        set(dm.overdetermined_variables),
        set(dm.underdetermined_variables),
        set(dm.wellposed_variables),
    )
    # The parts partition equations and variables.
    assert over_e | under_e | well_e == equations and len(over_e) + len(under_e) + len(
        well_e
    ) == len(equations)
    assert over_v | under_v | well_v == variables and len(over_v) + len(under_v) + len(
        well_v
    ) == len(variables)
    # Over-determined equations use only their own variables, with surplus equations.
    assert all(incidence[e] <= over_v for e in over_e)
    assert len(over_e) - len(over_v) == len(dm.unmatched_equations)
    # Under-determined variables appear only in their own equations.
    assert all(not (incidence[e] & under_v) for e in equations - under_e)
    assert len(under_v) - len(under_e) == len(dm.unmatched_variables)
    # The well-posed part is square, perfectly matched, and uses no under-determined variable.
    assert len(well_e) == len(well_v)
    assert all(dm.matching[e] in well_v for e in well_e)
    # Relabelling equations and variables gives the same parts (relabelled): the
    # decomposition does not depend on which maximum matching was found.
    variable_order = list(range(n_vars))
    random.shuffle(variable_order)
    equation_order = list(range(len(incidence)))
    random.shuffle(equation_order)
    shuffled = [{variable_order[v] for v in incidence[e]} for e in equation_order]
    other = dulmage_mendelsohn(shuffled, n_vars)
    position = {e: i for i, e in enumerate(equation_order)}
    assert set(other.overdetermined_equations) == {position[e] for e in over_e}
    assert set(other.underdetermined_variables) == {variable_order[v] for v in under_v}
    assert set(other.wellposed_variables) == {variable_order[v] for v in well_v}


# ---------------------------------------------------------------------- regularity


def pendulum() -> tuple[Structure, dict]:
    """Cartesian pendulum, first-order form."""
    return named(
        [["dx", "vx"], ["dy", "vy"], ["dvx", "T", "x"], ["dvy", "T", "y"], ["x", "y"]],
        {"x": "dx", "y": "dy", "vx": "dvx", "vy": "dvy"},
    )


def test_pendulum_is_structurally_regular_even_though_index_three():
    structure, _ = pendulum()
    assert check_structural_regularity(structure) is None


def test_singular_system_reports_over_and_under_determined_base_variables():
    # der(x) = f(x), y = g(x), y = h(x): y over-determined; z appears nowhere.
    structure, index = named([["dx", "x"], ["y", "x"], ["y", "x"]], {"x": "dx"})
    z = structure.n_vars
    structure = Structure.from_incidence(structure.incidence, z + 1, [(index["x"], index["dx"])])
    dm = check_structural_regularity(structure)
    assert dm is not None
    assert dm.overdetermined_equations == [0, 1, 2]
    assert dm.overdetermined_variables == sorted([index["x"], index["y"]])
    assert dm.underdetermined_variables == [z]
    # Derivatives are merged into their base variable, never reported themselves.
    assert index["dx"] not in dm.overdetermined_variables + dm.wellposed_variables


def test_derivative_equations_are_not_counted_twice():
    structure, _ = pendulum()
    structure.differentiate_equation(4)
    assert check_structural_regularity(structure) is None
