"""Pantelides index reduction and dummy-derivative state selection, on integer structures."""

from __future__ import annotations

import itertools
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from acausal.compile.pantelides import (
    PantelidesResult,
    StructurallySingular,
    algebraic_variables,
    pantelides,
    structural_index,
)
from acausal.compile.state_selection import candidate_variables, lower_equations, state_selections
from acausal.compile.structure import Structure, check_structural_regularity, maximum_matching
from acausal.errors import SingularSystemError


def indexed(
    names: list[str], equations: list[list[str]], derivatives: dict[str, str]
) -> tuple[Structure, dict[str, int]]:
    """A structure whose variable ``names[i]`` has index i; ``derivatives`` maps x to der(x)."""
    index = {name: i for i, name in enumerate(names)}
    structure = Structure.from_incidence(
        [{index[n] for n in equation} for equation in equations],
        len(names),
        [(index[a], index[b]) for a, b in derivatives.items()],
    )
    return structure, index


def pendulum() -> tuple[Structure, dict[str, int]]:
    """der(x) = vx, der(y) = vy, m der(vx) = -T x/L, m der(vy) = -T y/L - m g, x² + y² = L²."""
    return indexed(
        ["x", "y", "vx", "vy", "T", "dx", "dy", "dvx", "dvy"],
        [["dx", "vx"], ["dy", "vy"], ["dvx", "T", "x"], ["dvy", "T", "y"], ["x", "y"]],
        {"x": "dx", "y": "dy", "vx": "dvx", "vy": "dvy"},
    )


def rigid_masses() -> tuple[Structure, dict[str, int]]:
    """s1 = s2, der(s_i) = v_i, m_i der(v_i) = f_i, f1 + f2 = F."""
    return indexed(
        ["s1", "s2", "v1", "v2", "f1", "f2", "ds1", "ds2", "dv1", "dv2"],
        [["s1", "s2"], ["ds1", "v1"], ["ds2", "v2"], ["dv1", "f1"], ["dv2", "f2"], ["f1", "f2"]],
        {"s1": "ds1", "s2": "ds2", "v1": "dv1", "v2": "dv2"},
    )


def rigid_chain(masses: int) -> Structure:
    """Masses joined rigidly in a line: index 3, a single coupled component."""
    names: dict[str, int] = {}

    def var(name: str) -> int:
        return names.setdefault(name, len(names))

    derivatives = [(var(f"{b}{i}"), var(f"d{b}{i}")) for i in range(masses) for b in ("s", "v")]
    incidence = []
    for i in range(masses):
        incidence.append({var(f"ds{i}"), var(f"v{i}")})
        incidence.append({var(f"dv{i}"), var(f"f{i}")})
        forces = {var(f"f{i}")}
        if i > 0:
            forces.add(var(f"g{i - 1}"))
        if i < masses - 1:
            forces.add(var(f"g{i}"))
        incidence.append(forces)
    for j in range(masses - 1):
        incidence.append({var(f"s{j}"), var(f"s{j + 1}")})
    return Structure.from_incidence(incidence, len(names), derivatives)


# ---------------------------------------------------------------------- invariants


def check_pantelides_invariants(original: Structure, result: PantelidesResult) -> None:
    """Everything the symbolic layer relies on after Pantelides."""
    structure = result.structure
    structure.check()
    n_equations, n_vars = original.n_equations, original.n_vars
    assert result.original_equation_count == n_equations
    assert result.original_variable_count == n_vars
    # Originals keep their indices and incidence; only -1 links may have been filled.
    assert structure.incidence[:n_equations] == original.incidence
    for v in range(n_vars):
        assert original.var_derivative[v] in (-1, structure.var_derivative[v])
    # New variables and equations are listed in creation order, parents first.
    assert [v for v, _ in result.new_variables] == list(range(n_vars, structure.n_vars))
    for new, parent in result.new_variables:
        assert structure.var_derivative[parent] == new and structure.antiderivative(new) == parent
    assert [e for e, _ in result.derivative_equations] == list(
        range(n_equations, structure.n_equations)
    )
    for new, parent in result.derivative_equations:
        assert parent < new and structure.eq_derivative[parent] == new
        parent_incidence = structure.incidence[parent]
        expected = parent_incidence | {structure.var_derivative[v] for v in parent_incidence}
        assert structure.incidence[new] == expected
    # The highest-order system is perfectly matched.
    highest_variables = set(structure.highest_order_variables())
    highest_equations = set(structure.highest_order_equations())
    assert set(result.assignment) == highest_variables
    assert sorted(result.assignment.values()) == sorted(highest_equations)
    for variable, equation in result.assignment.items():
        assert variable in structure.incidence[equation]
    # Differentiation counts are the lengths of the eq_derivative chains.
    for equation, count in enumerate(result.differentiations):
        current, length = structure.eq_derivative[equation], 0
        while current != -1:
            current, length = structure.eq_derivative[current], length + 1
        assert count == length
    assert check_structural_regularity(structure) is None


def check_selection(result: PantelidesResult, component, selection) -> None:
    """Conditions (1) and (2) and the state count for one selection."""
    structure = result.structure
    candidates = set(candidate_variables(result))
    demoted = set(selection.demoted)
    assert len(demoted) == len(component.equations)
    assert demoted <= set(component.candidates) <= candidates
    assert set(selection.states) == set(component.candidates) - demoted
    assert len(selection.states) == len(component.candidates) - len(component.equations)
    # (1) a perfect matching of the lower equations to the demoted variables.
    assert sorted(selection.matching) == component.equations
    assert sorted(selection.matching.values()) == sorted(demoted)
    for equation, variable in selection.matching.items():
        assert variable in structure.incidence[equation]
    # (2) closed under derivative within the candidates.
    for variable in demoted:
        derivative = structure.var_derivative[variable]
        if derivative in candidates:
            assert derivative in demoted


def brute_force_selections(result: PantelidesResult) -> set[frozenset[int]]:
    """All valid demoted sets, over the whole system at once."""
    structure = result.structure
    lower = lower_equations(result)
    candidates = candidate_variables(result)
    valid = set()
    for chosen in itertools.combinations(candidates, len(lower)):
        demoted = set(chosen)
        closed = all(
            structure.var_derivative[v] in demoted
            for v in demoted
            if structure.var_derivative[structure.var_derivative[v]] != -1
        )
        if not closed:
            continue
        sub_incidence = [structure.incidence[e] & demoted for e in lower]
        if len(maximum_matching(sub_incidence, structure.n_vars)) == len(lower):
            valid.add(frozenset(demoted))
    return valid


def textbook_pantelides(structure: Structure) -> list[int]:
    """Pantelides as printed (cold start, depth first): differentiation counts only."""
    work = structure.copy()
    assign = [-1] * work.n_vars

    def augment(equation, coloured_equations, coloured_variables):
        coloured_equations.add(equation)
        for v in sorted(work.incidence[equation]):
            if work.var_derivative[v] == -1 and assign[v] == -1:
                assign[v] = equation
                return True
        for v in sorted(work.incidence[equation]):
            if work.var_derivative[v] == -1 and v not in coloured_variables:
                coloured_variables.add(v)
                if augment(assign[v], coloured_equations, coloured_variables):
                    assign[v] = equation
                    return True
        return False

    for start in range(structure.n_equations):
        equation = start
        while True:
            coloured_equations, coloured_variables = set(), set()
            if augment(equation, coloured_equations, coloured_variables):
                break
            for v in sorted(coloured_variables):
                work.add_derivative_variable(v)
            for e in sorted(coloured_equations):
                work.differentiate_equation(e)
            assign.extend([-1] * (work.n_vars - len(assign)))
            for v in coloured_variables:
                assign[work.var_derivative[v]] = work.eq_derivative[assign[v]]
            equation = work.eq_derivative[equation]
    counts = []
    for equation in range(structure.n_equations):
        current, length = work.eq_derivative[equation], 0
        while current != -1:
            current, length = work.eq_derivative[current], length + 1
        counts.append(length)
    return counts


@st.composite
def regular_structures(draw, max_base=7):
    """Random DAEs with a perfect matching of equations to base variables."""
    n_base = draw(st.integers(1, max_base))
    orders = draw(st.lists(st.integers(0, 2), min_size=n_base, max_size=n_base))
    index, derivatives, n_vars = {}, [], 0
    for base, order in enumerate(orders):
        for k in range(order + 1):
            index[base, k] = n_vars
            n_vars += 1
        derivatives += [(index[base, k], index[base, k + 1]) for k in range(order)]
    permutation = draw(st.permutations(range(n_base)))
    incidence = []
    for equation in range(n_base):
        base = permutation[equation]
        own = index[base, draw(st.integers(0, orders[base]))]
        extra = draw(st.sets(st.integers(0, n_vars - 1), max_size=4))
        incidence.append({own} | extra)
    return Structure.from_incidence(incidence, n_vars, derivatives)


@st.composite
def any_structures(draw):
    """Random DAEs, possibly unbalanced or singular."""
    n_vars = draw(st.integers(1, 8))
    links = draw(st.lists(st.integers(0, n_vars - 1), max_size=3, unique=True))
    derivatives, used = [], set()
    for variable in links:
        targets = [v for v in range(n_vars) if v != variable and v not in used and v not in links]
        if targets:
            derivative = draw(st.sampled_from(targets))
            used.add(derivative)
            derivatives.append((variable, derivative))
    incidence = draw(
        st.lists(st.sets(st.integers(0, n_vars - 1), max_size=4), min_size=1, max_size=7)
    )
    return Structure.from_incidence(incidence, n_vars, derivatives)


# ---------------------------------------------------------------------- the pendulum

PENDULUM_SELECTIONS = {
    # demoted -> states (x, y positions; vx, vy velocities; dx, dy = der(x), der(y))
    ("x", "y", "dx", "dy"): ("vx", "vy"),  # positions from the constraints
    ("x", "vx", "dx", "dy"): ("y", "vy"),  # the textbook choice
    ("x", "vy", "dx", "dy"): ("y", "vx"),
    ("x", "vx", "vy", "dx"): ("y", "dy"),
    ("y", "vx", "dx", "dy"): ("x", "vy"),
    ("y", "vy", "dx", "dy"): ("x", "vx"),  # the textbook choice
    ("y", "vx", "vy", "dy"): ("x", "dx"),
}


def test_pendulum_differentiates_the_constraint_twice():
    structure, index = pendulum()
    result = pantelides(structure)
    check_pantelides_invariants(structure, result)
    assert result.differentiations == [1, 1, 0, 0, 2]
    assert structural_index(result) == 3
    ddx, ddy = 9, 10
    # d/dt(constraint), then d/dt of der(x) = vx and der(y) = vy, then d²/dt²(constraint).
    assert result.derivative_equations == [(5, 4), (6, 0), (7, 1), (8, 5)]
    assert result.new_variables == [(ddx, index["dx"]), (ddy, index["dy"])]
    x, y, dx, dy = index["x"], index["y"], index["dx"], index["dy"]
    assert result.structure.incidence[8] == {x, y, dx, dy, ddx, ddy}
    assert lower_equations(result) == [0, 1, 4, 5]
    assert candidate_variables(result) == sorted(
        index[n] for n in ("x", "y", "vx", "vy", "dx", "dy")
    )
    assert algebraic_variables(result) == [index["T"]]
    # The acceleration-tension system is what the highest-order equations solve.
    assert result.assignment[index["T"]] in (2, 3)


def test_pendulum_state_selections_are_exactly_the_seven_valid_ones():
    structure, index = pendulum()
    result = pantelides(structure)
    preference = [1.0] * result.structure.n_vars
    [component] = state_selections(result, preference, max_per_component=100)
    assert component.exhaustive
    assert component.equations == [0, 1, 4, 5]
    assert component.candidates == sorted(index[n] for n in ("x", "y", "vx", "vy", "dx", "dy"))
    found = {frozenset(s.demoted): frozenset(s.states) for s in component.selections}
    expected = {
        frozenset(index[n] for n in demoted): frozenset(index[n] for n in states)
        for demoted, states in PENDULUM_SELECTIONS.items()
    }
    assert found == expected
    assert set(found) == brute_force_selections(result)
    for selection in component.selections:
        check_selection(result, component, selection)
        assert len(selection.states) == 2


def test_pendulum_selections_follow_preference():
    structure, index = pendulum()
    result = pantelides(structure)
    # x and vx have fixed start values: rather keep them as states.
    preference = [1.0] * result.structure.n_vars
    preference[index["x"]] = preference[index["vx"]] = 10.0
    [component] = state_selections(result, preference)
    names = {i: n for n, i in index.items()}
    order = [tuple(sorted(names[v] for v in s.states)) for s in component.selections]
    assert order[0] == ("vx", "x")
    scores = [s.score for s in component.selections]
    assert scores == sorted(scores) and scores[0] == 4.0
    assert len(component.selections) == 7  # fewer than max_per_component = 8
    assert len(state_selections(result, preference, max_per_component=2)[0].selections) == 2
    # The greedy (used for large components) finds the same best selection here.
    [greedy] = state_selections(result, preference, max_subsets=0)
    assert not greedy.exhaustive and len(greedy.selections) == 1
    check_selection(result, greedy, greedy.selections[0])
    assert greedy.selections[0].demoted == component.selections[0].demoted


# ---------------------------------------------------------------------- other known answers


def test_rigidly_joined_masses_are_index_three_with_two_states():
    structure, index = rigid_masses()
    result = pantelides(structure)
    check_pantelides_invariants(structure, result)
    assert result.differentiations == [2, 1, 1, 0, 0, 0]
    assert structural_index(result) == 3
    [component] = state_selections(result, [1.0] * result.structure.n_vars, 100)
    assert component.equations == [0, 1, 2, 6]
    assert len(component.selections) == 7
    assert {frozenset(s.demoted) for s in component.selections} == brute_force_selections(result)
    for selection in component.selections:
        check_selection(result, component, selection)
        assert len(selection.states) == 2
    names = {i: n for n, i in index.items()}
    states = {tuple(sorted(names[v] for v in s.states)) for s in component.selections}
    assert ("s1", "v1") in states and ("s2", "v2") in states
    assert ("v1", "v2") in states  # positions from the constraint: structurally valid too


def test_index_one_algebraic_loop_needs_no_differentiation():
    # der(x) = -x + y, y = z + x, z = sin(y)
    structure, index = indexed(
        ["x", "dx", "y", "z"], [["dx", "x", "y"], ["y", "z", "x"], ["z", "y"]], {"x": "dx"}
    )
    result = pantelides(structure)
    check_pantelides_invariants(structure, result)
    assert result.differentiations == [0, 0, 0]
    assert result.derivative_equations == [] and result.new_variables == []
    assert result.structure == structure
    assert algebraic_variables(result) == [index["y"], index["z"]]
    assert structural_index(result) == 1
    assert state_selections(result, [0.0] * 4) == []


def test_explicit_ode_is_index_zero():
    # der(x) = v, der(v) = -x
    structure, index = indexed(
        ["x", "v", "dx", "dv"], [["dx", "v"], ["dv", "x"]], {"x": "dx", "v": "dv"}
    )
    result = pantelides(structure)
    check_pantelides_invariants(structure, result)
    assert structural_index(result) == 0
    assert structural_index(result, has_algebraic=True) == 1
    assert result.assignment == {index["dx"]: 0, index["dv"]: 1}
    assert candidate_variables(result) == [index["x"], index["v"]]


def test_structurally_singular_system_raises_with_its_decomposition():
    # der(x) = f(x), y = g(x), y = h(x); z appears in no equation.
    structure, index = indexed(
        ["x", "dx", "y", "z"], [["dx", "x"], ["y", "x"], ["y", "x"]], {"x": "dx"}
    )
    with pytest.raises(StructurallySingular) as raised:
        pantelides(structure)
    error = raised.value
    assert isinstance(error, SingularSystemError)
    dm = error.decomposition
    assert dm.overdetermined_equations == [0, 1, 2]
    assert dm.overdetermined_variables == [index["x"], index["y"]]
    assert dm.underdetermined_variables == [index["z"]]
    assert dm.wellposed_equations == []
    assert error.details["overdetermined_equations"] == [0, 1, 2]
    assert "structurally singular" in str(error)


def test_system_that_would_make_pantelides_loop_forever_is_rejected():
    # x = sin(t) and der(x) = cos(t): one variable, two equations. Without the
    # regularity check Pantelides would differentiate both equations forever.
    structure, _ = indexed(["x", "dx"], [["x"], ["dx"]], {"x": "dx"})
    with pytest.raises(StructurallySingular) as raised:
        pantelides(structure)
    dm = raised.value.decomposition
    assert dm.overdetermined_equations == [0, 1] and dm.overdetermined_variables == [0]
    assert len(dm.unmatched_equations) == 1


def test_structural_index_definition():
    structure, _ = pendulum()
    result = pantelides(structure)
    assert structural_index(result, has_algebraic=False) == 3
    result.differentiations = [0] * len(result.differentiations)
    assert structural_index(result, has_algebraic=False) == 0
    assert structural_index(result, has_algebraic=True) == 1


# ---------------------------------------------------------------------- properties


@settings(max_examples=300, deadline=None)
@given(regular_structures())
def test_pantelides_invariants_on_random_regular_structures(structure):
    assert check_structural_regularity(structure) is None
    result = pantelides(structure)
    check_pantelides_invariants(structure, result)
    # The warm start and breadth-first search change no differentiation count.
    assert result.differentiations == textbook_pantelides(structure)
    assert pantelides(structure) == result  # deterministic


@settings(max_examples=300, deadline=None)
@given(any_structures())
def test_pantelides_terminates_or_raises_on_any_structure(structure):
    decomposition = check_structural_regularity(structure)
    if decomposition is not None:
        with pytest.raises(StructurallySingular) as raised:
            pantelides(structure)
        assert raised.value.decomposition == decomposition
        assert raised.value.decomposition.unmatched_equations or (
            raised.value.decomposition.unmatched_variables
        )
    else:
        check_pantelides_invariants(structure, pantelides(structure))


@settings(max_examples=300, deadline=None)
@given(regular_structures(), st.data())
def test_every_state_selection_is_valid(structure, data):
    result = pantelides(structure)
    n_vars = result.structure.n_vars
    preference = data.draw(st.lists(st.integers(0, 3), min_size=n_vars, max_size=n_vars))
    components = state_selections(result, preference, max_per_component=10**6)
    lower = lower_equations(result)
    assert sorted(e for c in components for e in c.equations) == lower
    in_components = {v for c in components for v in c.candidates}
    assert in_components <= set(candidate_variables(result))
    total_states = 0
    for component in components:
        assert component.exhaustive and component.selections
        scores = [s.score for s in component.selections]
        assert scores == sorted(scores)
        for selection in component.selections:
            check_selection(result, component, selection)
        total_states += len(component.selections[0].states)
    # Candidates outside every component are always states: |S| = |candidates| - L.
    outside = len(candidate_variables(result)) - len(in_components)
    assert total_states + outside == len(candidate_variables(result)) - len(lower)
    # Per-component enumeration is complete: it multiplies out to the global answer.
    if len(list(itertools.combinations(candidate_variables(result), len(lower)))) <= 3000:
        combined = {
            frozenset().union(*(s.demoted for s in choice))
            for choice in itertools.product(*(c.selections for c in components))
        }
        assert combined == brute_force_selections(result)
    # The greedy used for large components is always valid too.
    for component in state_selections(result, preference, max_subsets=0):
        assert len(component.selections) == 1
        check_selection(result, component, component.selections[0])


# ---------------------------------------------------------------------- scale


@pytest.mark.parametrize("masses", [500, pytest.param(2500, marks=pytest.mark.slow)])
def test_rigid_chain_scales(masses):
    structure = rigid_chain(masses)  # 4 * masses - 1 equations
    start = time.perf_counter()
    result = pantelides(structure)
    components = state_selections(result, [1.0] * result.structure.n_vars)
    elapsed = time.perf_counter() - start
    assert structural_index(result) == 3
    [component] = components
    assert not component.exhaustive
    check_selection(result, component, component.selections[0])
    assert len(component.selections[0].states) == 2
    assert elapsed < masses / 250  # about 2 s for 10^4 equations on a slow machine
