"""Radio groups (connected components of the radius graph) and their summary block."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from syncsbc import load_scenario, simulate
from syncsbc.measure.groups import group_count, group_series, groups_block
from syncsbc.net.graph import radius_graph


def test_group_count_links_chains_and_splits_far_clusters():
    left = [(0.0, 0.0), (0.5, 0.0), (1.0, 0.0)]  # a chain: 0 and 2 are 1 m apart but linked through 1
    right = [(3.0, 0.0), (3.2, 0.1)]
    pos = np.array(left + right)
    assert group_count(pos, 0.6) == 2
    assert group_count(pos, 0.4) == 4  # the chain breaks, the right pair (0.22 m) holds
    assert group_count(pos, 2.5) == 1
    assert group_count(pos[:1], 0.1) == 1 and group_count(pos[:0], 0.1) == 0


def test_group_count_boundary_is_inclusive_like_the_medium():
    assert group_count(np.array([(0.0, 0.0), (0.8, 0.0)]), 0.8) == 1


def test_group_series_reads_robot_blocks_and_block_counts_after_t_gt():
    rows = []
    for k, t in enumerate([0.0, 1.0, 2.0, 3.0]):
        gap = 0.5 if k < 2 else 2.0  # together, then apart
        rows += [[t, 0, 0.0, 0.0], [t, 1, gap, 0.0]]
    times, counts = group_series(np.array(rows), 2, 1.0)
    assert times.tolist() == [0.0, 1.0, 2.0, 3.0] and counts.tolist() == [1, 1, 2, 2]
    block = groups_block(times, counts, 1.0, since_s=1.0)
    assert block.samples == 3 and block.max == 2 and block.final == 2
    assert block.mean == pytest.approx(5 / 3) and block.split_fraction == pytest.approx(2 / 3)
    empty = groups_block(times, counts, 1.0, since_s=10.0)
    assert empty.samples == 0 and empty.mean is None


def test_a_run_reports_groups_at_its_radius(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(
        "duration_s: 4\nrobots: {count: 4, placement: {kind: explicit, poses: "
        "[{x_m: 0.2, y_m: 0.2}, {x_m: 0.35, y_m: 0.2}, {x_m: 1.5, y_m: 1.2}, {x_m: 1.35, y_m: 1.2}]}}\n"
        "behavior: {schedule: [{controller: D1}]}\nclassifier: {model: oracle}\nprotocol: {stack: esb}\n"
        "network: {radius_m: 0.3}\noutput: {tof_stream: false}\n"
    )
    summary = simulate(load_scenario(path)).summary
    assert summary.groups.radius_m == 0.3
    assert summary.groups.max >= 2  # the two pairs, 1.6 m apart, cannot hear each other
    wide = simulate(load_scenario(path, overrides=["network.radius_m=2.5"])).summary
    assert wide.groups.max == 1 and wide.groups.samples == summary.groups.samples > 0


@settings(deadline=None)
@given(st.lists(st.tuples(st.floats(0, 3), st.floats(0, 3)), min_size=1, max_size=30),
       st.floats(0.01, 2.0), st.floats(0.0, 1.0))
def test_group_count_matches_networkx_and_never_grows_with_the_radius(points, radius, extra):
    pos = np.array(points)
    n = group_count(pos, radius)
    assert n == nx.number_connected_components(radius_graph(pos, radius))
    assert 1 <= n <= len(pos)
    assert group_count(pos, radius + extra) <= n  # a wider radius only adds links
