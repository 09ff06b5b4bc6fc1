"""Compiled (numba) range tests of the neighbourhood cache (``syncsbc.net.neighbours``), one call each.

Both loops do the arithmetic of the Python versions they replace in float64, operation for operation
(``dx*dx + dy*dy <= reach2``; no fused multiply-add), so the verdicts are the same bit for bit
(tests/test_net_neighbours.py checks them against the Python loop and brute force).

Units: metres, square metres.
"""

from __future__ import annotations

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
def receivers(pos, indptr, indices, sender, reach2_m2, out):
    """Write into ``out`` the candidates ``indices[indptr[sender]:indptr[sender + 1]]`` (in that order)
    within ``sqrt(reach2_m2)`` of ``sender`` at ``pos``; returns how many."""
    x = pos[sender, 0]
    y = pos[sender, 1]
    k = 0
    for c in range(indptr[sender], indptr[sender + 1]):
        j = indices[c]
        dx = pos[j, 0] - x
        dy = pos[j, 1] - y
        if dx * dx + dy * dy <= reach2_m2:
            out[k] = j
            k += 1
    return k
