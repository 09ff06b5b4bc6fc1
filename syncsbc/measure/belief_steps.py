"""Each robot's beliefs b and s as a step function, kept from belief-log rows fed in blocks.

A belief-log row (beliefs.csv's column order: time_s, robot, P, I, b, s per class, anomaly) sets its
robot's b and s (a value above 0.5 is held) from its time on; of several rows of one robot at one time
the last one counts. Only the rows where a robot's (b, s) changes are kept, so memory grows with belief
changes, not with rows or with robots x rows (the one time grid of
:func:`syncsbc.measure.sync.belief_series`). The metrics of :mod:`syncsbc.measure.sync` are the same on
either form.
"""

from __future__ import annotations

from array import array

import numpy as np

from .sync import RobotSeries


class BeliefSteps:
    """Feed belief-log rows with :meth:`add` (blocks in log order, each robot's rows in time order), then
    read :attr:`robots`: per robot (times (k,) s, b (k, M), s (k, M)), its change points."""

    def __init__(self, n_robots: int, n_classes: int):
        self.n, self.m = int(n_robots), int(n_classes)
        self.n_rows = 0  #: rows fed so far
        # Each robot's last row, held back until a later row shows it is not overwritten at its time.
        self._pending = np.zeros(self.n, dtype=bool)
        self._pending_t = np.zeros(self.n)
        self._pending_v = np.zeros((self.n, 2 * self.m), dtype=bool)
        self._last_v = np.zeros((self.n, 2 * self.m), dtype=bool)  # value in force: empty at first
        self._robot, self._t = array("q"), array("d")
        self._v: list[np.ndarray] = []
        self._robots: list[RobotSeries] | None = None

    def add(self, rows: np.ndarray) -> None:
        """Take a block of belief-log rows ((k, 3 + 4M), beliefs.csv's column order)."""
        rows = np.asarray(rows, dtype=float).reshape(-1, 3 + 4 * self.m)
        if not len(rows):
            return
        self.n_rows += len(rows)
        self._robots = None
        m, p = self.m, self._pending
        held = np.flatnonzero(p)
        robot = np.concatenate([held, rows[:, 1].astype(np.int64)])
        t = np.concatenate([self._pending_t[held], rows[:, 0]])
        v = np.concatenate([self._pending_v[held], rows[:, 2 + 2 * m : 2 + 4 * m] > 0.5])
        order = np.argsort(robot, kind="stable")  # by robot, each robot's rows in order
        robot, t, v = robot[order], t[order], v[order]
        same_robot_next = np.append(robot[1:] == robot[:-1], False)
        last_of_robot = ~same_robot_next
        overwritten = same_robot_next & np.append(t[1:] == t[:-1], False)
        # each robot's last row waits for the next block; the rest is final
        p[:] = False
        p[robot[last_of_robot]] = True
        self._pending_t[robot[last_of_robot]] = t[last_of_robot]
        self._pending_v[robot[last_of_robot]] = v[last_of_robot]
        final = ~overwritten & ~last_of_robot
        self._commit(robot[final], t[final], v[final])

    def _commit(self, robot: np.ndarray, t: np.ndarray, v: np.ndarray) -> None:
        """Keep the rows (grouped by robot, in time order) that change their robot's value."""
        if not len(robot):
            return
        prev = np.empty_like(v)
        prev[1:] = v[:-1]
        first = np.append(True, robot[1:] != robot[:-1])
        prev[first] = self._last_v[robot[first]]
        change = np.any(v != prev, axis=1)
        last = np.append(robot[1:] != robot[:-1], True)
        self._last_v[robot[last]] = v[last]
        self._robot.extend(robot[change].tolist())
        self._t.extend(t[change].tolist())
        self._v.append(v[change])

    @property
    def robots(self) -> list[RobotSeries]:
        """Per robot its change points (times s, b (k, M), s (k, M)), the rows held back included."""
        if self._robots is None:
            held = np.flatnonzero(self._pending)
            # a held-back row is its robot's last: kept when it changes the value in force
            held = held[np.any(self._pending_v[held] != self._last_v[held], axis=1)]
            robot = np.concatenate([np.frombuffer(self._robot, dtype=np.int64), held]).astype(np.int64)
            t = np.concatenate([np.frombuffer(self._t, dtype=float), self._pending_t[held]])
            v = np.concatenate([*self._v, self._pending_v[held]]).reshape(-1, 2 * self.m)
            order = np.argsort(robot, kind="stable")  # by robot, each robot's changes in time order
            robot, t, v = robot[order], t[order], v[order]
            bounds = np.searchsorted(robot, np.arange(self.n + 1))
            m = self.m
            self._robots = [(t[a:b], v[a:b, :m], v[a:b, m:]) for a, b in zip(bounds[:-1], bounds[1:])]
        return self._robots
