"""Compiled (numba) range tests of the neighbourhood cache (``syncsbc.net.neighbours``), one call each.

Both loops do the arithmetic of the Python versions they replace in float64, operation for operation
(``dx*dx + dy*dy <= reach2``; no fused multiply-add), so the verdicts are the same bit for bit
(tests/test_net_neighbours.py checks them against the Python loop and brute force).

Units: metres, square metres.
"""

from __future__ import annotations

import numpy as np
from numba import njit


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
    written to ``lists``' tail (see :func:`candidate_lists`); returns how many.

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


def candidate_lists(indptr, indices):
    """The int64 array :func:`receivers` reads: CSR offsets (N + 1), then the candidates, then room for N
    receivers; the receivers of a call start at ``output_offset``."""
    n = len(indptr) - 1
    lists = np.zeros(n + 1 + len(indices) + n, dtype=np.int64)
    lists[: n + 1] = indptr
    lists[n + 1 : n + 1 + len(indices)] = indices
    return lists


def output_offset(lists, n_robots):
    """Where :func:`receivers` writes in ``lists``."""
    return n_robots + 1 + int(lists[n_robots])
