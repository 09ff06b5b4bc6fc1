"""Where each robot is at a run time, for the live radio's range test: a replayed trace or a fixed graph.

``PositionTrace`` holds robots.csv's samples of a recorded run (blocks of N rows per sample time) and
answers ``at(t_s)`` with the (N, 2) positions of the last sample at or before ``t_s`` (the first
sample before it), so a live run sees the recorded motion in real time. ``fixed`` keeps the first
sample for the whole run: the radius graph of the placement.
"""

from __future__ import annotations

import bisect

import numpy as np


class PositionTrace:
    """Positions over time, metres, from robots.csv rows (time_s, robot, x_m, y_m, ...)."""

    def __init__(self, rows: np.ndarray, n_robots: int, fixed: bool = False):
        rows = np.asarray(rows, dtype=float)
        n = int(n_robots)
        if len(rows) < n or n < 1:
            raise ValueError(f"robots.csv holds {len(rows)} rows, fewer than one sample of {n} robots")
        blocks = rows[: len(rows) // n * n].reshape(-1, n, rows.shape[1])
        if fixed:
            blocks = blocks[:1]
        order = np.argsort(blocks[:, :, 1], axis=1, kind="stable")
        self._pos = np.stack([b[o][:, 2:4] for b, o in zip(blocks, order)])  #: (T, N, 2)
        self._times = blocks[:, 0, 0].tolist()  #: sample times, s
        self.fixed = fixed

    def at(self, t_s: float) -> np.ndarray:
        """(N, 2) positions holding at run time ``t_s``, metres."""
        k = max(0, bisect.bisect_right(self._times, t_s) - 1)
        return self._pos[k]
