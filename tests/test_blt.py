"""Block-lower-triangular sorting and tearing on integer incidence."""

from __future__ import annotations

import networkx as nx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from acausal.compile.blt import Block, Tearing, block_lower_triangular, check_tearing, tear
from acausal.compile.pantelides import pantelides
from acausal.compile.structure import Structure, maximum_matching


@st.composite
def matched_systems(draw, max_size=9):
    """A square system with a perfect matching (equation e solves variable permutation[e])."""
    size = draw(st.integers(1, max_size))
    permutation = draw(st.permutations(range(size)))
    incidence = [
        {permutation[e]} | draw(st.sets(st.integers(0, size - 1), max_size=3)) for e in range(size)
    ]
    return incidence, {e: permutation[e] for e in range(size)}


def assert_valid_sorting(incidence, matching, blocks):
    equations = sorted(matching)
    assert sorted(e for b in blocks for e in b.equations) == equations
    solved_in = {}
    for position, block in enumerate(blocks):
        assert block.equations == sorted(block.equations)
        assert block.variables == [matching[e] for e in block.equations]
        for variable in block.variables:
            solved_in[variable] = position
    graph = nx.DiGraph()
    for e in equations:
        graph.add_node(e)
        for v in incidence[e]:
            if v in solved_in:
                graph.add_edge(next(f for f in equations if matching[f] == v), e)
    for position, block in enumerate(blocks):
        # Topological: everything a block uses is solved by it or an earlier block.
        for e in block.equations:
            assert all(solved_in[v] <= position for v in incidence[e] if v in solved_in)
        # Each block is one strongly connected component (no block can be split).
        assert nx.is_strongly_connected(graph.subgraph(block.equations))


# ---------------------------------------------------------------------- sorting


def test_triangular_system_sorts_into_scalar_blocks_in_dependency_order():
    # e2 solves c from b, e0 solves b from a, e1 solves a.
    incidence = [{0, 1}, {0}, {1, 2}]
    blocks = block_lower_triangular(incidence, [0, 1, 2], [0, 1, 2], {0: 1, 1: 0, 2: 2})
    assert blocks == [Block([1], [0]), Block([0], [1]), Block([2], [2])]


def test_algebraic_loop_is_one_block_and_known_variables_are_ignored():
    # e0, e1 couple a and b; e2 solves c from b; variable 9 is known everywhere.
    incidence = [{0, 1, 9}, {0, 1, 9}, {1, 2, 9}]
    blocks = block_lower_triangular(incidence, [0, 1, 2], [0, 1, 2], {0: 0, 1: 1, 2: 2})
    assert blocks == [Block([0, 1], [0, 1]), Block([2], [2])]


def test_independent_blocks_are_ordered_by_smallest_equation():
    incidence = [{2}, {1}, {0}]
    blocks = block_lower_triangular(incidence, [2, 0, 1], [0, 1, 2], {0: 2, 1: 1, 2: 0})
    assert [b.equations for b in blocks] == [[0], [1], [2]]


def test_bad_matching_is_rejected():
    with pytest.raises(ValueError, match="not matched"):
        block_lower_triangular([{0}, {0, 1}], [0, 1], [0, 1], {0: 0})
    with pytest.raises(ValueError, match="two equations"):
        block_lower_triangular([{0}, {0, 1}], [0, 1], [0, 1], {0: 0, 1: 0})
    with pytest.raises(ValueError, match="without an equation"):
        block_lower_triangular([{0}], [0], [0, 1], {0: 0})


@settings(max_examples=300, deadline=None)
@given(matched_systems())
def test_sorting_is_topological_with_strongly_connected_blocks(system):
    incidence, matching = system
    blocks = block_lower_triangular(incidence, list(matching), sorted(matching.values()), matching)
    assert_valid_sorting(incidence, matching, blocks)
    assert block_lower_triangular(incidence, list(matching), list(matching.values()), matching) == (
        blocks
    )


def test_pendulum_after_state_selection_sorts_into_the_tension_block():
    # x0 y1 vx2 vy3 T4 dx5 dy6 dvx7 dvy8; Pantelides adds ddx9, ddy10 and
    # equations 5 = d(e4), 6 = d(e0), 7 = d(e1), 8 = d(e5).
    structure = Structure.from_incidence(
        [{5, 2}, {6, 3}, {7, 4, 0}, {8, 4, 1}, {0, 1}], 9, [(0, 5), (1, 6), (2, 7), (3, 8)]
    )
    extended = pantelides(structure).structure
    states = {0, 2}  # x and vx
    unknowns = [v for v in range(extended.n_vars) if v not in states]
    matching = maximum_matching(extended.incidence, extended.n_vars, unknowns)
    blocks = block_lower_triangular(extended.incidence, range(9), unknowns, matching)
    # der(x) from e0 and y from the constraint, der(y) from its derivative, then vy,
    # then tension, accelerations and second derivatives together.
    assert [b.equations for b in blocks] == [[0], [4], [5], [1], [2, 3, 6, 7, 8]]
    assert [b.variables for b in blocks[:4]] == [[5], [1], [6], [3]]
    assert sorted(blocks[-1].variables) == [4, 7, 8, 9, 10]


# ---------------------------------------------------------------------- tearing


def test_resistor_ladder_loop_tears_one_voltage():
    # Source V -R1- node 1 -R3- node 2, R2 and R4 to ground:
    # V - v1 = R1 i1, v1 = R2 i2, v1 - v2 = R3 i3, v2 = R4 i4, i1 = i2 + i3, i3 = i4.
    v1, v2, i1, i2, i3, i4 = range(6)
    incidence = [{v1, i1}, {v1, i2}, {v1, v2, i3}, {v2, i4}, {i1, i2, i3}, {i3, i4}]
    matching = maximum_matching(incidence, 6)
    [block] = block_lower_triangular(incidence, range(6), range(6), matching)
    solvable = {(e, v) for e in range(6) for v in incidence[e]}  # linear, constant coefficients
    tearing = tear(block, incidence, solvable)
    assert tearing == Tearing(
        inner=[(0, i1), (1, i2), (4, i3), (2, v2), (3, i4)],
        tearing_variables=[v1],
        residual_equations=[5],
    )
    check_tearing(tearing, block, incidence, solvable)


def test_pendulum_acceleration_tension_block_tears_the_tension():
    # m dvx = -T x/L (2), m dvy = -T y/L - m g (3), ddx = dvx (6), ddy = dvy (7),
    # x ddx + y ddy + dx² + dy² = 0 (8). Only constant coefficients may be divided by.
    T, dvx, dvy, ddx, ddy = 4, 7, 8, 9, 10
    incidence = {2: {dvx, T, 0}, 3: {dvy, T, 1}, 6: {5, 2, ddx, dvx}, 7: {6, 3, ddy, dvy}}
    incidence[8] = {0, 1, 5, 6, ddx, ddy}
    incidence_list = [incidence.get(e, set()) for e in range(9)]
    block = Block([2, 3, 6, 7, 8], [T, dvy, dvx, ddy, ddx])
    solvable = {(2, dvx), (3, dvy), (6, ddx), (6, dvx), (7, ddy), (7, dvy)}
    tearing = tear(block, incidence_list, solvable)
    assert tearing.tearing_variables == [T]
    assert tearing.residual_equations == [8]
    assert tearing.inner == [(2, dvx), (3, dvy), (6, ddx), (7, ddy)]
    check_tearing(tearing, block, incidence_list, solvable)


def test_nothing_solvable_tears_everything():
    incidence = [{0, 1}, {0, 1}]
    tearing = tear(Block([0, 1], [0, 1]), incidence, set())
    assert tearing == Tearing([], [0, 1], [0, 1])


def test_scalar_blocks():
    incidence = [{0, 3}]
    assert tear(Block([0], [0]), incidence, {(0, 0)}) == Tearing([(0, 0)], [], [])
    assert tear(Block([0], [0]), incidence, set()) == Tearing([], [0], [0])


def test_malformed_block_falls_back_to_tearing_every_variable():
    # Variable 1 appears in no equation of the block: greedy cannot be square.
    incidence = [{0}, {0}]
    tearing = tear(Block([0, 1], [0, 1]), incidence, {(0, 0), (1, 0)})
    assert tearing == Tearing([], [0, 1], [0, 1], fallback=True)


@pytest.mark.parametrize("pairing", ["matched", "shuffled"])
def test_large_tearing_is_checked_through_the_block_matching(pairing):
    # A ring of 600 equations, none solvable explicitly: every variable is torn,
    # more than the reduced-incidence check handles, so the block's own matching
    # decides. A block whose lists are not paired is matched again.
    n = 600
    incidence = [{i, (i + 1) % n, n + i} for i in range(n)]  # n + i: known variables
    variables = list(range(n)) if pairing == "matched" else [(i + 7) % n for i in range(n)]
    if pairing == "shuffled":
        variables = list(reversed(variables))
    tearing = tear(Block(list(range(n)), variables), incidence, set())
    assert not tearing.fallback
    assert len(tearing.tearing_variables) == n and tearing.inner == []


def test_structurally_singular_large_block_falls_back():
    # e0 and e1 both use only variable 0: no perfect matching, although the greedy
    # tearing (every variable, every equation) is square.
    n = 600
    incidence = [{0}, {0}] + [{1, i} for i in range(2, n)]
    tearing = tear(Block(list(range(n)), list(range(n))), incidence, set())
    assert tearing.fallback


def test_check_tearing_rejects_a_wrong_order():
    incidence = [{0}, {0, 1}]
    block = Block([0, 1], [0, 1])
    solvable = {(0, 0), (1, 1)}
    check_tearing(Tearing([(0, 0), (1, 1)], [], []), block, incidence, solvable)
    with pytest.raises(ValueError, match="at its turn"):
        check_tearing(Tearing([(1, 1), (0, 0)], [], []), block, incidence, solvable)
    with pytest.raises(ValueError, match="explicitly"):
        check_tearing(Tearing([(0, 0), (1, 1)], [], []), block, incidence, {(0, 0)})
    with pytest.raises(ValueError, match="partition"):
        check_tearing(Tearing([(0, 0)], [], []), block, incidence, solvable)


@settings(max_examples=400, deadline=None)
@given(matched_systems(max_size=10), st.data())
def test_random_blocks_tear_into_a_valid_square_sequence(system, data):
    incidence, matching = system
    pairs = sorted((e, v) for e in matching for v in incidence[e])
    solvable = set(data.draw(st.lists(st.sampled_from(pairs), unique=True)))
    for block in block_lower_triangular(
        incidence, list(matching), list(matching.values()), matching
    ):
        tearing = tear(block, incidence, solvable)
        check_tearing(tearing, block, incidence, solvable)
        # A structurally nonsingular block never needs the fallback.
        assert not tearing.fallback
        assert len(tearing.tearing_variables) == len(tearing.residual_equations)
        assert len(tearing.inner) + len(tearing.tearing_variables) == len(block.variables)
        if all(pair in solvable for pair in zip(block.equations, block.variables, strict=True)):
            # Solving along the matching is possible, so greedy tears fewer than all.
            assert len(block.variables) == 1 or len(tearing.tearing_variables) < len(
                block.variables
            )
