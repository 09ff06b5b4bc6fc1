"""Line-of-sight tests: does a robot body or an obstacle segment lie across a link?

Robots are discs of ``body_radius_m``; obstacles are wall segments ((x0, y0), (x1, y1)) in metres.
A link from the sender to a receiver is blocked by another robot whose centre lies within
``body_radius_m`` of the segment joining them, or by an obstacle segment that crosses it.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

Segment = tuple[tuple[float, float], tuple[float, float]]


def arena_walls(width_m: float, height_m: float) -> list[Segment]:
    """The four walls of a ``width_m`` x ``height_m`` arena with its lower-left corner at the origin.

    Being the sides of a convex region, they never cross a link between two robots inside it.
    """
    w, h = float(width_m), float(height_m)
    return [((0.0, 0.0), (w, 0.0)), ((w, 0.0), (w, h)), ((w, h), (0.0, h)), ((0.0, h), (0.0, 0.0))]


def blocked_by_robots(
    positions: np.ndarray, sender: int, receivers: Sequence[int], body_radius_m: float, blockers: np.ndarray
) -> np.ndarray:
    """Bool per receiver: some robot in ``blockers`` (indices) other than the two ends lies across the link."""
    recv = np.asarray(receivers, dtype=np.intp)
    blk = np.asarray(blockers, dtype=np.intp)
    blk = blk[blk != sender]
    if recv.size == 0 or blk.size == 0:
        return np.zeros(recv.size, dtype=bool)
    origin = positions[sender]
    b = positions[recv] - origin  # (k, 2) link vectors
    a = positions[blk] - origin  # (m, 2) blocker offsets
    bb = np.einsum("ij,ij->i", b, b)
    t = np.clip((a @ b.T) / np.where(bb > 0, bb, 1.0), 0.0, 1.0)  # (m, k) closest point along each link
    dx = a[:, None, 0] - t * b[None, :, 0]
    dy = a[:, None, 1] - t * b[None, :, 1]
    near = dx * dx + dy * dy < body_radius_m * body_radius_m
    near &= blk[:, None] != recv[None, :]
    return near.any(axis=0)


def blocked_by_walls(positions: np.ndarray, sender: int, receivers: Sequence[int], walls: np.ndarray) -> np.ndarray:
    """Bool per receiver: some wall segment (``walls`` shaped (S, 2, 2)) properly crosses the link."""
    recv = np.asarray(receivers, dtype=np.intp)
    if recv.size == 0 or len(walls) == 0:
        return np.zeros(recv.size, dtype=bool)
    p = positions[sender]
    q = positions[recv]  # (k, 2)
    a, c = walls[:, 0], walls[:, 1]  # (S, 2)

    def orient(o, u, v):  # sign of the cross product (u - o) x (v - o), broadcast
        return np.sign((u[..., 0] - o[..., 0]) * (v[..., 1] - o[..., 1]) - (u[..., 1] - o[..., 1]) * (v[..., 0] - o[..., 0]))

    P, Q = p[None, None, :], q[None, :, :]
    A, C = a[:, None, :], c[:, None, :]
    d1, d2 = orient(A, C, P), orient(A, C, Q)
    d3, d4 = orient(P, Q, A), orient(P, Q, C)
    return ((d1 * d2 < 0) & (d3 * d4 < 0)).any(axis=0)
