"""The first pair of overlapping discs among explicit poses, in near-linear time (a grid of 2r cells)."""

from __future__ import annotations

import math
from collections import defaultdict
from typing import Sequence

import numpy as np

#: Discs of radius r that do not overlap put at most 4 centres into one 2r x 2r cell.
_MAX_APART_PER_CELL = 4


def first_overlap(points: Sequence[tuple[float, float]], radius_m: float) -> tuple[int, int] | None:
    """The smallest (i, j), i < j, whose centres are closer than ``2 * radius_m``, or None.

    The same pair a double loop over i then j would report first; each point is compared only with
    points in its own and the eight neighbouring cells of side ``2 * radius_m``.
    """
    n = len(points)
    if n < 2:
        return None
    cell = 2.0 * radius_m
    xy = np.asarray(points, dtype=float).reshape(n, 2)
    cells = np.floor(xy / cell).astype(np.int64)
    cells -= cells.min(axis=0) - 1
    span = int(cells[:, 1].max()) + 2
    ids = cells[:, 0] * span + cells[:, 1]
    order = np.argsort(ids, kind="stable")
    sorted_ids = ids[order]
    _, counts = np.unique(sorted_ids, return_counts=True)
    if counts.max() > _MAX_APART_PER_CELL:  # some cell must hold an overlap: find the first by scanning
        return _scan(points, cell)
    best = None
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            target = ids + dx * span + dy
            lo = np.searchsorted(sorted_ids, target, side="left")
            hi = np.searchsorted(sorted_ids, target, side="right")
            width = hi - lo
            if not width.any():
                continue
            i = np.repeat(np.arange(n), width)
            starts = np.repeat(lo, width)
            offsets = np.arange(len(i)) - np.repeat(np.cumsum(width) - width, width)
            j = order[starts + offsets]
            keep = j > i
            i, j = i[keep], j[keep]
            d = np.hypot(xy[i, 0] - xy[j, 0], xy[i, 1] - xy[j, 1])
            hit = d < cell
            if hit.any():
                k = np.lexsort((j[hit], i[hit]))[0]
                pair = (int(i[hit][k]), int(j[hit][k]))
                best = pair if best is None or pair < best else best
    return best


def _scan(points: Sequence[tuple[float, float]], cell: float) -> tuple[int, int] | None:
    grid: dict[tuple[int, int], list[int]] = defaultdict(list)
    keys = []
    for i, (x, y) in enumerate(points):
        key = (math.floor(x / cell), math.floor(y / cell))
        keys.append(key)
        grid[key].append(i)
    for i, (x, y) in enumerate(points):
        cx, cy = keys[i]
        best = None
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for j in grid.get((cx + dx, cy + dy), ()):
                    if j > i and (best is None or j < best):
                        px, py = points[j]
                        if math.hypot(x - px, y - py) < cell:
                            best = j
        if best is not None:
            return i, best
    return None
