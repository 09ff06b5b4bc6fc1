"""Communication groups: how many pieces the swarm's radio graph falls into over time.

At every robots.csv sample the robots within ``radius_m`` of each other are linked (the medium's
range test: ``dx*dx + dy*dy <= r*r`` in float64) and the connected components counted. One group
means every robot can reach every other over some multi-hop path; two or more means part of the
swarm is out of range of the rest, so no message can cross between them (the paper's explanation
for ESI's longer delays on aggregation: "groups whose communication radius does not overlap").
The nominal radius is used: per-robot radii, occlusion and faults are ignored here.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from .summary import GroupsBlock


def group_count(positions: np.ndarray, radius_m: float) -> int:
    """Connected components of the radius graph over ``positions`` (N, 2), metres."""
    n = len(positions)
    if n < 2:
        return n
    pos = np.asarray(positions, dtype=float)
    # Candidates from a KD-tree with a hair of slack, then the exact float64 test the medium applies.
    pairs = cKDTree(pos).query_pairs(radius_m * (1 + 1e-9) + 1e-12, output_type="ndarray").reshape(-1, 2)
    d = pos[pairs[:, 0]] - pos[pairs[:, 1]]
    pairs = pairs[d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] <= radius_m * radius_m]
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    return int(connected_components(graph, directed=False)[0])


def group_series(robots: np.ndarray, n_robots: int, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(sample times in s, group count per sample) from robots.csv rows (time_s, robot, x_m, y_m, ...),
    which come in blocks of ``n_robots`` rows per sample time."""
    if n_robots < 1 or len(robots) < n_robots:
        return np.zeros(0), np.zeros(0, dtype=int)
    blocks = np.asarray(robots[: len(robots) // n_robots * n_robots], dtype=float).reshape(-1, n_robots, robots.shape[1])
    counts = np.array([group_count(b[:, 2:4], radius_m) for b in blocks], dtype=int)
    return blocks[:, 0, 0], counts


def groups_block(times: np.ndarray, counts: np.ndarray, radius_m: float, since_s: float | None) -> GroupsBlock:
    """summary.json's ``groups`` block: over the samples at or after ``since_s`` (t_GT; the whole run
    when None) the mean and largest group count, the count at the last sample and the fraction of
    samples with more than one group."""
    start = 0.0 if since_s is None else float(since_s)
    sel = counts[times >= start]
    block = GroupsBlock(radius_m=float(radius_m), since_s=start, samples=int(len(sel)))
    if len(sel):
        block.mean, block.max, block.final = float(sel.mean()), int(sel.max()), int(sel[-1])
        block.split_fraction = float((sel > 1).mean())
    return block
