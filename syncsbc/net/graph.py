"""Radius graphs of robot positions (KD-tree backed), as networkx graphs for analysis and drawing.

"Within range" means ``dx*dx + dy*dy <= r*r`` in float64, the same test the medium applies, so a
graph edge and a delivery never disagree at the boundary.
"""

from __future__ import annotations

from typing import Sequence

import networkx as nx
import numpy as np
from scipy.spatial import cKDTree


def squared_distances(positions: np.ndarray, origin: int) -> np.ndarray:
    """Squared distance of every robot to robot ``origin``, square metres (N,)."""
    d = positions - positions[origin]
    return d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]


def radius_pairs(positions: np.ndarray, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (i, j), i < j, within ``radius_m``, shaped (E, 2) in lexicographic order, and their
    squared distances (E,), square metres."""
    pos = np.asarray(positions, dtype=float)
    if len(pos) < 2:
        return np.empty((0, 2), dtype=np.intp), np.empty(0)
    pairs = cKDTree(pos).query_pairs(radius_m * (1 + 1e-9) + 1e-12, output_type="ndarray").reshape(-1, 2)
    pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
    d = pos[pairs[:, 0]] - pos[pairs[:, 1]]
    d2 = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]
    keep = d2 <= radius_m * radius_m
    return pairs[keep], d2[keep]


def _radii(n: int, radii_m: float | Sequence[float]) -> np.ndarray:
    return np.broadcast_to(np.asarray(radii_m, dtype=float), (n,))


def _nodes(g: nx.Graph, pos: np.ndarray) -> None:
    g.add_nodes_from((i, {"pos": (float(x), float(y))}) for i, (x, y) in enumerate(pos))


def radius_graph(positions: np.ndarray, radii_m: float | Sequence[float]) -> nx.Graph:
    """Undirected graph: nodes 0..N-1 with ``pos`` (x, y) metres; an edge, with ``dist_m``, when each
    robot is within the other's radius (``radii_m``: one radius, or one per robot)."""
    pos = np.asarray(positions, dtype=float).reshape(-1, 2)
    radii = _radii(len(pos), radii_m)
    g = nx.Graph()
    _nodes(g, pos)
    if len(pos) < 2:
        return g
    pairs, d2 = radius_pairs(pos, float(radii.max()))
    r = np.minimum(radii[pairs[:, 0]], radii[pairs[:, 1]])
    keep = d2 <= r * r
    g.add_edges_from(
        (i, j, {"dist_m": dd}) for (i, j), dd in zip(pairs[keep].tolist(), np.sqrt(d2[keep]).tolist())
    )
    return g


def hearing_digraph(positions: np.ndarray, radii_m: float | Sequence[float]) -> nx.DiGraph:
    """Directed graph: an edge i -> j, with ``dist_m``, when j is within i's transmit radius."""
    pos = np.asarray(positions, dtype=float).reshape(-1, 2)
    radii = _radii(len(pos), radii_m)
    g = nx.DiGraph()
    _nodes(g, pos)
    if len(pos) < 2:
        return g
    pairs, d2 = radius_pairs(pos, float(radii.max()))
    for (i, j), dd2 in zip(pairs.tolist(), d2.tolist()):
        if dd2 <= radii[i] * radii[i]:
            g.add_edge(i, j, dist_m=dd2**0.5)
        if dd2 <= radii[j] * radii[j]:
            g.add_edge(j, i, dist_m=dd2**0.5)
    return g
