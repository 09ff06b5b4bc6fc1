"""Compiled (numba) parts of the neighbourhood cache (``syncsbc.net.neighbours``), one call each: the
skin check, the range test on a sender's candidates and the rebuild of every candidate list.

The range tests are the float64 arithmetic of the Python versions, operation for operation
(``dx*dx + dy*dy <= reach2``; no fused multiply-add), so the verdicts are the same bit for bit
(tests/test_net_neighbours.py checks them against the Python loop, the KD-tree pairs and brute force).

Units: metres, square metres.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..core.cells import sort_into_cells


@njit(cache=True, nogil=True)
def moved_beyond(pos, ref, limit_m):
    """Whether any coordinate of ``pos`` (N, 2) differs from ``ref`` by more than ``limit_m``."""
    n, k = pos.shape
    for i in range(n):
        for c in range(k):
            if abs(pos[i, c] - ref[i, c]) > limit_m:
                return True
    return False


@njit(cache=True, nogil=True)
def receivers(pos, lists, sender, reach2_m2):
    """The candidates of ``sender`` within ``sqrt(reach2_m2)`` of it at ``pos`` (N, 2), in list order,
    written to ``lists``' tail (see :func:`lists_within`); returns how many.

    One int64 array carries the lists and the output (numba's call costs grow with the argument count,
    and this call is made at every broadcast of a moving swarm).
    """
    n = pos.shape[0]
    out = n + 1 + lists[n]
    x = pos[sender, 0]
    y = pos[sender, 1]
    k = 0
    for c in range(n + 1 + lists[sender], n + 1 + lists[sender + 1]):
        j = lists[c]
        dx = pos[j, 0] - x
        dy = pos[j, 1] - y
        if dx * dx + dy * dy <= reach2_m2:
            lists[out + k] = j
            k += 1
    return k


@njit(cache=True, nogil=True)
def lists_within(pos, radius_m):
    """The candidate lists of every robot: the others within ``radius_m`` of it at ``pos`` (N, 2), in
    ascending order, as one int64 array: CSR offsets (N + 1), the lists, then room for N receivers
    (:func:`receivers` writes them at :func:`output_offset`). Found in a grid of cells at least
    ``radius_m`` wide, so each robot looks at the 3 x 3 cells around its own.

    A pair is in when ``dx*dx + dy*dy <= radius_m**2`` (``graph.radius_pairs``'s test).
    """
    n = pos.shape[0]
    r2 = radius_m * radius_m
    if n == 0:
        return np.zeros(1, dtype=np.int64)
    xmin = xmax = pos[0, 0]
    ymin = ymax = pos[0, 1]
    for i in range(n):
        x = pos[i, 0]
        y = pos[i, 1]
        xmin = min(xmin, x)
        xmax = max(xmax, x)
        ymin = min(ymin, y)
        ymax = max(ymax, y)
    cell = radius_m if radius_m > 0 else 1.0
    # No more than about 4 cells a robot: a wider cell still holds everything within radius_m.
    while ((xmax - xmin) / cell + 1) * ((ymax - ymin) / cell + 1) > 4 * n + 16:
        cell *= 2.0
    nx = int((xmax - xmin) / cell) + 1
    ny = int((ymax - ymin) / cell) + 1
    start, order, key = sort_into_cells(pos[:, 0] - xmin, pos[:, 1] - ymin, cell, nx, ny)
    count = np.zeros(n + 1, dtype=np.int64)
    for sweep in range(2):  # count, then fill
        if sweep == 1:
            for i in range(n):
                count[i + 1] += count[i]
            lists = np.zeros(n + 1 + count[n] + n, dtype=np.int64)
            lists[: n + 1] = count
        for i in range(n):
            x = pos[i, 0]
            y = pos[i, 1]
            at = n + 1 + count[i] if sweep == 1 else 0
            m = 0
            cx, cy = key[i] % nx, key[i] // nx
            for gy in range(max(cy - 1, 0), min(cy + 2, ny)):
                for gx in range(max(cx - 1, 0), min(cx + 2, nx)):
                    c = gy * nx + gx
                    for q in range(start[c], start[c + 1]):
                        j = order[q]
                        if j == i:
                            continue
                        dx = pos[j, 0] - x
                        dy = pos[j, 1] - y
                        if dx * dx + dy * dy <= r2:
                            if sweep == 1:
                                lists[at + m] = j
                            m += 1
            if sweep == 0:
                count[i + 1] = m
            else:
                lists[at : at + m] = np.sort(lists[at : at + m])
    return lists


def output_offset(lists, n_robots):
    """Where :func:`receivers` writes in ``lists``."""
    return n_robots + 1 + int(lists[n_robots])
