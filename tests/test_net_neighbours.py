"""The neighbourhood cache (Verlet list + positions key) against brute force and the radius graph."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from syncsbc.net.graph import radius_graph, radius_pairs, squared_distances
from syncsbc.net.neighbours import Neighbourhoods


def brute(pos, s, r):
    d2 = squared_distances(pos, s)
    return [j for j in range(len(pos)) if j != s and d2[j] <= r * r]


@given(
    st.integers(2, 30),
    st.floats(0.1, 1.0),
    st.lists(st.floats(0.0, 0.3), min_size=1, max_size=12),
    st.integers(0, 10**6),
)
def test_cache_equals_brute_force_while_robots_move_in_place(n, r, steps, seed):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0, 2, (n, 2))
    nb = Neighbourhoods(lambda: pos, [r * r] * n, skin_m=0.2)
    for step in steps:
        pos += rng.normal(0, step, (n, 2))  # sometimes within half the skin, sometimes far beyond
        nb.refresh()
        for s in range(n):
            recv, d2 = nb.of(s)
            assert list(recv) == brute(pos, s, r)
            assert d2 == [float(squared_distances(pos, s)[j]) for j in recv]


def test_per_robot_reach_and_graph_agree_with_the_same_test():
    rng = np.random.default_rng(1)
    pos = rng.uniform(0, 3, (40, 2))
    radii = rng.uniform(0.2, 1.0, 40)
    nb = Neighbourhoods(lambda: pos, (radii**2).tolist())
    nb.refresh()
    for s in range(40):
        assert list(nb.of(s)[0]) == brute(pos, s, radii[s])
    g = radius_graph(pos, radii)
    mutual = {(i, j) for i in range(40) for j in range(i + 1, 40) if j in brute(pos, i, radii[i]) and i in brute(pos, j, radii[j])}
    assert set(g.edges) == mutual


def test_radius_pairs_boundary_is_inclusive():
    pos = np.array([[0.0, 0.0], [0.3, 0.4], [1.0, 0.0]])  # 0-1 exactly 0.5 m apart
    pairs, d2 = radius_pairs(pos, 0.5)
    assert pairs.tolist() == [[0, 1]] and d2[0] <= 0.25


@given(
    st.integers(2, 40),
    st.floats(0.1, 1.0),
    st.lists(st.floats(0.0, 0.3), min_size=1, max_size=12),
    st.integers(0, 10**6),
    st.booleans(),
)
def test_compiled_receivers_equal_the_python_test_and_brute_force(n, r, steps, seed, strided):
    """Without distances the skin check and the range test run compiled: same receivers, in the same
    order, on every step, on a contiguous array or a strided view as the world hands out."""
    rng = np.random.default_rng(seed)
    state = np.zeros((n, 6))
    state[:, 1:3] = rng.uniform(0, 2, (n, 2))
    pos = state[:, 1:3] if strided else state[:, 1:3].copy()
    radii = rng.uniform(0.3 * r, r, n)
    python = Neighbourhoods(lambda: pos, (radii**2).tolist(), skin_m=0.2)
    compiled = Neighbourhoods(lambda: pos, (radii**2).tolist(), skin_m=0.2, distances=False)
    for step in steps:
        pos += rng.normal(0, step, (n, 2))
        python.refresh()
        compiled.refresh()
        for s in range(n):
            recv, d2 = compiled.of(s)
            assert d2 is None
            assert recv == python.of(s)[0]
            assert list(recv) == brute(pos, s, radii[s])
        a, b = rng.integers(0, n, 2).tolist()
        assert compiled.d2(a, b) == python.d2(a, b)


@given(
    st.integers(0, 60),
    st.floats(0.05, 1.5),
    st.integers(0, 10**6),
    st.sampled_from(["uniform", "clustered", "line"]),
)
def test_compiled_lists_equal_the_kd_tree_pairs(n, radius, seed, layout):
    """The compiled cell-list rebuild finds exactly the pairs the KD-tree query keeps, each robot's list
    ascending, on spread, clustered and collinear swarms (a grid of one cell, or of many)."""
    from syncsbc.net import neighbours_compiled

    rng = np.random.default_rng(seed)
    if layout == "uniform":
        pos = rng.uniform(-1, 6, (n, 2))
    elif layout == "clustered":
        pos = rng.normal(2.0, 0.05, (n, 2))
    else:
        pos = np.column_stack([rng.uniform(0, 30, n), np.zeros(n)])
    lists = neighbours_compiled.lists_within(pos, radius)
    pairs, _ = radius_pairs(pos, radius)
    want = [[] for _ in range(n)]
    for i, j in pairs.tolist():
        want[i].append(j)
        want[j].append(i)
    offsets = lists[: n + 1]
    got = [lists[n + 1 + offsets[i] : n + 1 + offsets[i + 1]].tolist() for i in range(n)]
    assert got == [sorted(w) for w in want]
    assert neighbours_compiled.output_offset(lists, n) == n + 1 + offsets[n] and len(lists) == n + 1 + offsets[n] + n
