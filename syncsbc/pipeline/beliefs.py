"""The belief log: each robot's P, I, b, s and anomaly likelihood over time (beliefs.csv)."""

from __future__ import annotations

import io

import numpy as np

from ..core.columns import belief_columns
from ..protocols.base import ProtocolView


class BeliefLog:
    """Rows appended whenever a robot's protocol takes a prediction or changes a belief."""

    def __init__(self, n_robots: int, n_classes: int):
        self.n = n_robots
        self.m = n_classes
        self._rows: list[np.ndarray] = []
        self.events: list[tuple[float, int, str]] = []

    def record(self, t_s: float, robot: int, view: ProtocolView) -> None:
        row = np.empty(3 + 4 * self.m)
        row[0], row[1] = t_s, robot
        m = self.m
        row[2 : 2 + m] = view.P
        row[2 + m : 2 + 2 * m] = view.I
        row[2 + 2 * m : 2 + 3 * m] = view.b
        row[2 + 3 * m : 2 + 4 * m] = view.s
        row[-1] = view.anomaly
        self._rows.append(row)

    def event(self, t_s: float, robot: int, kind: str) -> None:
        self.events.append((t_s, robot, kind))

    def array(self) -> np.ndarray:
        """(rows, 3 + 4M) array in the column order of :func:`belief_columns`."""
        return np.array(self._rows).reshape(-1, 3 + 4 * self.m)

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
