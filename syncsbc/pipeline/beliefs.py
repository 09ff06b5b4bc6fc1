"""The belief log: each robot's P, I, b, s and anomaly likelihood over time (beliefs.csv)."""

from __future__ import annotations

import io

import numpy as np

from ..core.columns import belief_columns
from ..protocols.base import ProtocolView


#: Rows per block of the log (rows are written into preallocated blocks: 8 bytes per value, no per-row object).
BLOCK_ROWS = 4096


class BeliefLog:
    """Rows appended whenever a robot's protocol takes a prediction or changes a belief."""

    def __init__(self, n_robots: int, n_classes: int):
        self.n = n_robots
        self.m = n_classes
        self._blocks: list[np.ndarray] = []  # full blocks
        self._block = np.empty((BLOCK_ROWS, 3 + 4 * n_classes))
        self._fill = 0
        self.events: list[tuple[float, int, str]] = []

    def record(self, t_s: float, robot: int, view: ProtocolView) -> None:
        if self._fill == BLOCK_ROWS:
            self._blocks.append(self._block)
            self._block = np.empty_like(self._block)
            self._fill = 0
        row = self._block[self._fill]
        self._fill += 1
        row[0], row[1] = t_s, robot
        m = self.m
        row[2 : 2 + m] = view.P
        row[2 + m : 2 + 2 * m] = view.I
        row[2 + 2 * m : 2 + 3 * m] = view.b
        row[2 + 3 * m : 2 + 4 * m] = view.s
        row[-1] = view.anomaly

    def event(self, t_s: float, robot: int, kind: str) -> None:
        self.events.append((t_s, robot, kind))

    def array(self) -> np.ndarray:
        """(rows, 3 + 4M) array in the column order of :func:`belief_columns`."""
        return np.concatenate([*self._blocks, self._block[: self._fill]])

    def series(self, robot: int, prefix: str) -> tuple[np.ndarray, np.ndarray]:
        """(time_s, (k, M) values) of one robot's P, I, b or s."""
        a = self.array()
        a = a[a[:, 1] == robot]
        k = "PIbs".index(prefix)
        return a[:, 0], a[:, 2 + k * self.m : 2 + (k + 1) * self.m]

    def to_csv(self, classes: tuple[str, ...]) -> str:
        buf = io.StringIO()
        buf.write(",".join(belief_columns(classes)) + "\n")
        a = self.array()
        if len(a):
            m = self.m
            fmt = ["%.4f", "%d"] + ["%.5f"] * (2 * m) + ["%d"] * (2 * m) + ["%.4f"]
            np.savetxt(buf, a, fmt=fmt, delimiter=",")
        return buf.getvalue()
