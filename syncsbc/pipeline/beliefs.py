"""The belief log: each robot's P, I, b, s and anomaly likelihood over time (beliefs.csv).

Rows go into preallocated blocks; each full block is also handed to the log's
:class:`~syncsbc.measure.belief_steps.BeliefSteps` (each robot's beliefs as a step function, what the
``sync`` block of summary.json is measured on). A log opened with ``stream`` (a beliefs.csv path)
writes every full block there and reuses it, so it holds one block whatever the run's length;
``close()`` writes the last rows.
"""

from __future__ import annotations

import io
import shutil
from pathlib import Path

import numpy as np

from ..core.columns import belief_columns
from ..measure.belief_steps import BeliefSteps
from ..protocols.base import ProtocolView


#: Rows per block of the log (rows are written into preallocated blocks: 8 bytes per value, no per-row object).
BLOCK_ROWS = 4096


def _fmt(m: int) -> list[str]:
    """printf formats of beliefs.csv's columns for ``m`` classes."""
    return ["%.4f", "%d"] + ["%.5f"] * (2 * m) + ["%d"] * (2 * m) + ["%.4f"]


class BeliefLog:
    """Rows appended whenever a robot's protocol takes a prediction or changes a belief.

    ``stream``: write beliefs.csv (``classes`` names its columns) as blocks fill, keeping none of them
    (``array``, ``series`` and ``to_csv`` then raise: the rows are in the file)."""

    def __init__(self, n_robots: int, n_classes: int, stream: str | Path | None = None,
                 classes: tuple[str, ...] = ()):
        self.n = n_robots
        self.m = n_classes
        self._blocks: list[np.ndarray] = []  # full blocks
        self._block = np.empty((BLOCK_ROWS, 3 + 4 * n_classes))
        self._fill = 0
        self.events: list[tuple[float, int, str]] = []
        self.steps = BeliefSteps(n_robots, n_classes)  #: the full blocks' beliefs as step functions
        self.keep = stream is None  #: whether the rows are held (else written to ``stream_path``)
        self.stream_path = None if stream is None else Path(stream)
        self._fh = None
        if self.stream_path is not None:
            if len(classes) != n_classes:
                raise ValueError("a streamed belief log needs its class names")
            self._fh = self.stream_path.open("w", encoding="utf-8", newline="")
            self._fh.write(",".join(belief_columns(classes)) + "\n")
        self.closed = False

    def record(self, t_s: float, robot: int, view: ProtocolView) -> None:
        if self._fill == BLOCK_ROWS:
            self._full()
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

    def _full(self) -> None:
        """The current block is full: to the step functions, then kept or written and reused."""
        self.steps.add(self._block)
        if self._fh is not None:
            np.savetxt(self._fh, self._block, fmt=_fmt(self.m), delimiter=",")
        else:
            self._blocks.append(self._block)
            self._block = np.empty_like(self._block)
        self._fill = 0

    def close(self) -> BeliefSteps:
        """The run is over: the last rows to the step functions (and the stream, then closed); returns the
        step functions of every row. No row may be recorded after."""
        if not self.closed:
            rest = self._block[: self._fill]
            self.steps.add(rest)
            if self._fh is not None:
                if len(rest):
                    np.savetxt(self._fh, rest, fmt=_fmt(self.m), delimiter=",")
                self._fh.close()
                self._fh = None
                self._fill = 0
            self.closed = True
        return self.steps

    def write_csv(self, path: str | Path) -> Path:
        """A streamed log's beliefs.csv at ``path``: its stream closed, and copied unless ``path`` is the
        stream; returns the path. (A held log: ``to_csv``.)"""
        if self.stream_path is None:
            raise RuntimeError("this belief log holds its rows: write to_csv(classes)")
        path = Path(path)
        self.close()
        if self.stream_path.resolve() != path.resolve():
            shutil.copyfile(self.stream_path, path)
        return path

    def _held(self) -> None:
        if not self.keep:
            raise RuntimeError(f"this belief log streamed its rows to {self.stream_path}; read them from there")

    def array(self) -> np.ndarray:
        """(rows, 3 + 4M) array in the column order of :func:`belief_columns`."""
        self._held()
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
            np.savetxt(buf, a, fmt=_fmt(self.m), delimiter=",")
        return buf.getvalue()
