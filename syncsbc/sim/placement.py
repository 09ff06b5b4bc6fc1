"""Initial robot poses: the authors' grid, non-overlapping random placement, or explicit poses.

Poses are (x_m, y_m, theta_rad) with the origin at the arena's lower-left corner, x along the width and
theta measured counter-clockwise from +x, wrapped to [-pi, pi). The arena size is
``arena.size_for(robots.count)``. ``syncsbc.scenario.world.check_placement`` validates a configuration
beforehand; the grid's layout comes from ``syncsbc.core.geometry`` for both, so every grid and explicit
configuration it accepts is placed here exactly as it checked it.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.geometry import wrap_angle
from ..scenario.world import ArenaConfig, ExplicitPlacement, GridPlacement, RandomPlacement, RobotsConfig

#: Candidates drawn at once per robot during rejection sampling (a speed knob; counted against max_tries).
_BATCH = 64


def initial_poses(arena: ArenaConfig, robots: RobotsConfig, rng: np.random.Generator) -> np.ndarray:
    """(N, 3) array of (x_m, y_m, theta_rad) for ``robots.count`` robots; ``rng`` is the placement stream.

    Raises ValueError when random placement cannot fit every robot within ``max_tries`` attempts each.
    """
    w, h = arena.size_for(robots.count)
    p = robots.placement
    if isinstance(p, GridPlacement):
        xy = p.layout(robots.count, w, robots.radius_m).centres(w, h)
        theta = rng.uniform(-math.pi, math.pi, robots.count) if p.heading == "random" else np.zeros(robots.count)
    elif isinstance(p, RandomPlacement):
        xy = random_positions(w, h, robots.count, robots.radius_m, p, rng)
        theta = rng.uniform(-math.pi, math.pi, robots.count)
    elif isinstance(p, ExplicitPlacement):
        arr = np.array([(q.x_m, q.y_m, q.theta_rad) for q in p.poses], dtype=float).reshape(-1, 3)
        xy, theta = arr[:, :2], arr[:, 2]
    else:  # pragma: no cover - the pydantic union admits only the three kinds
        raise TypeError(f"unknown placement {type(p).__name__}")
    return np.column_stack([xy, wrap_angle(theta)])


def random_positions(
    w: float, h: float, n: int, radius_m: float, p: RandomPlacement, rng: np.random.Generator
) -> np.ndarray:
    """(n, 2) uniformly random, non-overlapping centres, metres, by sequential rejection sampling.

    Centres keep ``radius_m + clearance_m`` from every wall and ``2 radius_m + clearance_m`` from each
    other. Accepted centres live in a cell grid of side equal to the minimum separation, so each
    candidate is checked against the 3 x 3 neighbouring cells only (at most 4 centres per cell).
    """
    margin = radius_m + p.clearance_m
    sep = 2 * radius_m + p.clearance_m
    lo_x, hi_x, lo_y, hi_y = margin, w - margin, margin, h - margin
    if hi_x < lo_x or hi_y < lo_y:
        raise ValueError(
            f"robots of radius {radius_m} m with clearance {p.clearance_m} m do not fit {w:.3f} m x {h:.3f} m"
        )
    gx = max(1, math.ceil(w / sep))
    gy = max(1, math.ceil(h / sep))
    cells = np.full((gx + 2, gy + 2, 4), -1, dtype=np.int64)  # padded by one cell on every side
    fill = np.zeros((gx + 2, gy + 2), dtype=np.int64)
    out = np.empty((n, 2))
    offsets = np.array([(a, b) for a in (-1, 0, 1) for b in (-1, 0, 1)])
    sep2 = sep * sep
    for k in range(n):
        tries = 0
        placed = False
        while tries < p.max_tries and not placed:
            m = min(_BATCH, p.max_tries - tries)
            cand = np.column_stack([rng.uniform(lo_x, hi_x, m), rng.uniform(lo_y, hi_y, m)])
            cx = np.minimum((cand[:, 0] // sep).astype(np.int64), gx - 1) + 1
            cy = np.minimum((cand[:, 1] // sep).astype(np.int64), gy - 1) + 1
            near = cells[cx[:, None] + offsets[:, 0], cy[:, None] + offsets[:, 1]].reshape(m, -1)  # (m, 36)
            pts = out[np.maximum(near, 0)]
            d2 = ((pts - cand[:, None, :]) ** 2).sum(axis=2)
            ok = np.all((near < 0) | (d2 >= sep2), axis=1)
            hit = np.flatnonzero(ok)
            if hit.size:
                j = hit[0]
                out[k] = cand[j]
                cells[cx[j], cy[j], fill[cx[j], cy[j]]] = k
                fill[cx[j], cy[j]] += 1
                placed = True
                tries += j + 1
            else:
                tries += m
        if not placed:
            raise ValueError(
                f"random placement could not fit robot {k} of {n} after {p.max_tries} tries "
                f"(arena {w:.3f} m x {h:.3f} m, radius {radius_m} m, clearance {p.clearance_m} m); "
                "use a larger arena, fewer robots, a smaller clearance or more max_tries"
            )
    return out
