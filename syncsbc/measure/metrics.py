"""Swarm-level metrics (Brown et al. 2018, as in the lab's swarmsim), one sample or a whole series.

With N robots at positions x_i (metres) and velocities v_i (m/s), centroid mu and r = half the arena
diagonal (metres), d_i = ||x_i - mu||:

- scatter           S  = sum d_i^2 / (r^2 N)                       (dimensionless)
- radial variance   RV = sum (d_i - mean_j d_j)^2 / (r^2 N)        (dimensionless; swarmsim multiplies by 20, we do not)
- average speed        = sum ||v_i|| / N                            (m/s)
- angular momentum     = sum v_i x (x_i - mu) / (r N)               (m/s)
- group rotation       = sum v_i x (x_i - mu) / d_i / N             (m/s; a robot at the centroid adds 0)

``a x b`` is the 2-D cross product a_x b_y - a_y b_x, so with y pointing up a swarm turning clockwise
has positive angular momentum and group rotation, counter-clockwise negative.
"""

from __future__ import annotations

import numpy as np

from ..core.columns import METRIC_NAMES  # metric names, in the column order of metrics.csv


def half_diagonal_m(arena_w_m: float, arena_h_m: float) -> float:
    """r = half the arena diagonal, metres (the normalising length of scatter and radial variance)."""
    if not (arena_w_m > 0 and arena_h_m > 0):
        raise ValueError(f"arena sides must be positive, got {arena_w_m} m x {arena_h_m} m")
    return 0.5 * float(np.hypot(arena_w_m, arena_h_m))


def _checked(positions, velocities, arena_w_m: float, arena_h_m: float, shape: str):
    """(x, v, N, r) as float arrays of ``shape`` ("(T, N, 2)" or "(N, 2)"), robots N and half diagonal r (m);
    ValueError for mismatched shapes or no robots."""
    x = np.asarray(positions, dtype=float)
    v = np.asarray(velocities, dtype=float)
    ndim = shape.count(",") + 1
    if x.ndim != ndim or x.shape[-1] != 2 or v.shape != x.shape:
        raise ValueError(f"positions and velocities must both be {shape}; got {x.shape} and {v.shape}")
    n = x.shape[-2]
    if n == 0:
        raise ValueError("swarm metrics need at least one robot")
    return x, v, n, half_diagonal_m(arena_w_m, arena_h_m)


def swarm_metrics_series(
    positions: np.ndarray, velocities: np.ndarray, arena_w_m: float, arena_h_m: float
) -> dict[str, np.ndarray]:
    """All metrics for T samples: positions and velocities (T, N, 2) in m and m/s -> name -> (T,) array."""
    x, v, n, r = _checked(positions, velocities, arena_w_m, arena_h_m, "(T, N, 2)")

    rel = x - x.mean(axis=1, keepdims=True)  # (T, N, 2), metres from the centroid
    dist = np.hypot(rel[..., 0], rel[..., 1])  # (T, N)
    cross = v[..., 0] * rel[..., 1] - v[..., 1] * rel[..., 0]  # v_i x (x_i - mu), (T, N)
    safe = np.where(dist > 0, dist, 1.0)
    tangential = np.where(dist > 0, cross / safe, 0.0)

    return {
        "scatter": (dist**2).sum(axis=1) / (r**2 * n),
        "radial_variance": ((dist - dist.mean(axis=1, keepdims=True)) ** 2).sum(axis=1) / (r**2 * n),
        "average_speed": np.hypot(v[..., 0], v[..., 1]).mean(axis=1),
        "angular_momentum": cross.sum(axis=1) / (r * n),
        "group_rotation": tangential.mean(axis=1),
    }


def swarm_metrics(
    positions: np.ndarray, velocities: np.ndarray, arena_w_m: float, arena_h_m: float
) -> dict[str, float]:
    """All metrics for one sample: positions (N, 2) metres, velocities (N, 2) m/s -> name -> value.

    The arithmetic of :func:`swarm_metrics_series` on one sample (the same values, bit for bit), in
    fewer numpy calls: the kernel takes a sample every few ticks.
    """
    x, v, n, r = _checked(positions, velocities, arena_w_m, arena_h_m, "(N, 2)")
    add = np.add.reduce  # a mean below is add.reduce / n, as in ndarray.mean

    rel = x - add(x, axis=0) / n  # (N, 2), metres from the centroid
    rx, ry = rel[:, 0], rel[:, 1]
    vx, vy = v[:, 0], v[:, 1]
    dist = np.hypot(rx, ry)
    cross = vx * ry - vy * rx
    safe = np.where(dist > 0, dist, 1.0)
    tangential = np.where(dist > 0, cross / safe, 0.0)
    return {
        "scatter": float(add(dist**2) / (r**2 * n)),
        "radial_variance": float(add((dist - add(dist) / n) ** 2) / (r**2 * n)),
        "average_speed": float(add(np.hypot(vx, vy)) / n),
        "angular_momentum": float(add(cross) / (r * n)),
        "group_rotation": float(add(tangential) / n),
    }
