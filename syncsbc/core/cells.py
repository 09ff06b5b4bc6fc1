"""Robots sorted into a uniform grid of square cells (compiled, numba): the lookup structure the
compiled ToF batch and the radio's neighbourhood rebuild both scan.

Units: metres.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def sort_into_cells(px, py, cell, nx, ny):
    """Robots at (px, py) sorted into ``nx`` x ``ny`` cells of side ``cell`` from the origin, row by row:
    (start (nx*ny + 1,), order (n,), key (n,)): the robots of cell c are ``order[start[c]:start[c + 1]]``
    in index order, and robot i is in cell ``key[i]``. Robots outside the grid go to its edge cells."""
    n = px.size
    key = np.empty(n, dtype=np.intp)
    start = np.zeros(nx * ny + 1, dtype=np.intp)
    for i in range(n):
        cx = min(max(int(math.floor(px[i] / cell)), 0), nx - 1)
        cy = min(max(int(math.floor(py[i] / cell)), 0), ny - 1)
        key[i] = cy * nx + cx
        start[key[i] + 1] += 1
    for c in range(nx * ny):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.intp)
    for i in range(n):  # in index order within each cell
        order[fill[key[i]]] = i
        fill[key[i]] += 1
    return start, order, key
