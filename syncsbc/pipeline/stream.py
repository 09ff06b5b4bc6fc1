"""Outputs streamed to the run directory while the run goes, so memory does not grow with simulated time.

A :class:`RunStream` takes the kernel recorder's robot rows and ToF reads as they are recorded and
writes them out in chunks: ``robots.csv`` grows line by line (the same bytes as writing the whole
array at the end: ``np.savetxt`` formats row by row), and ToF reads go to a spool file, sorted by robot
within each chunk, from which ``tof.npz`` is assembled at the end one robot's array at a time (the same
arrays, in the same member order, as ``np.savez_compressed`` of the in-memory streams). The message
journal streams its own ``messages.csv`` and the belief log its ``beliefs.csv``, neither keeping its
rows (:class:`syncsbc.net.journal.MessageJournal` with ``stream`` and ``keep=False``,
:class:`syncsbc.pipeline.beliefs.BeliefLog` with ``stream``; :class:`.simulation.Simulation` opens
them). What the summary needs from the robot rows (the communication groups at every sample) is
computed block by block as they arrive.

Held in memory at any time: at most ``CHUNK_ROWS`` robot rows, ``CHUNK_READS`` ToF reads, one robot's
ToF stream while ``tof.npz`` is written, per spooled chunk its offset, and per sample one group count.

Streaming is the default for runs whose rows would take more than ``AUTO_STREAM_BYTES`` in memory
(:func:`should_stream`); ``syncsbc run --stream/--no-stream`` chooses explicitly.
"""

from __future__ import annotations

import os
import zipfile
from array import array
from pathlib import Path

import numpy as np

from ..core.columns import ROBOTS_COLUMNS
from ..measure.groups import group_count
from ..scenario import Scenario
from ..sim.result import ROBOTS_FMT

#: Robot rows buffered before they are written to robots.csv.
CHUNK_ROWS = 1 << 13
#: ToF reads buffered before they are spooled.
CHUNK_READS = 1 << 15
#: Streaming is the default above this many bytes of rows a run would hold in memory.
AUTO_STREAM_BYTES = 64 * 2**20
_SPOOL = ".tof.spool"


def held_bytes(scenario: Scenario) -> float:
    """Bytes of robot rows, ToF reads and journal rows an in-memory run of ``scenario`` holds at its end."""
    sc = scenario
    n, t = sc.robots.count, sc.duration_s
    rows = n * t * sc.output.robots_rate_hz * 9 * 8
    reads = n * t * min(sc.sensor.rate_hz, 1.0 / sc.physics.dt_s) * 3 * 8 if sc.output.tof_stream else 0.0
    return rows + reads


def should_stream(scenario: Scenario, choice: bool | None = None) -> bool:
    """``choice`` when given, else whether the run would hold more than ``AUTO_STREAM_BYTES`` of rows."""
    return bool(choice) if choice is not None else held_bytes(scenario) > AUTO_STREAM_BYTES


class RunStream:
    """Robot rows to ``out_dir/robots.csv`` and ToF reads to ``out_dir/tof.npz``, written as they come.

    The kernel's recorder calls :meth:`robots` and :meth:`tof` (set it as ``recorder.sink``); call
    :meth:`close` after the run. ``radius_m``: count communication groups at every robot sample
    (``group_times_s``, ``group_counts``); None skips it. ``tof``: keep the ToF reads (``output.tof_stream``).
    """

    def __init__(self, out_dir: str | Path, n_robots: int, *, tof: bool = True, radius_m: float | None = None):
        self.out = Path(out_dir)
        self.out.mkdir(parents=True, exist_ok=True)
        self.n = int(n_robots)
        self.radius_m = radius_m
        self.group_times_s: list[float] = []
        self.group_counts: list[int] = []
        self.files: dict[str, Path] = {"robots.csv": self.out / "robots.csv"}
        self._rows_fh = self.files["robots.csv"].open("w", encoding="utf-8", newline="")
        self._rows_fh.write(",".join(ROBOTS_COLUMNS) + "\n")
        self._blocks: list[np.ndarray] = []
        self._n_rows = 0
        self._tof = bool(tof)
        self._reads: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self._n_reads = 0
        self._spool_path = self.out / _SPOOL
        self._spool = self._spool_path.open("wb") if self._tof else None
        # Offset (bytes) of every spooled chunk: each robot's first read in it (N + 1 int64), then the
        # chunk's times and distances (float64), sorted by robot.
        self._chunks = array("q")
        self._offset = 0
        self.closed = False

    # ----------------------------------------------------------------- recorder sink

    def robots(self, block: np.ndarray) -> None:
        """One sample of every robot: an (N, 9) block of robots.csv rows."""
        if self.radius_m is not None and len(block) == self.n and self.n > 0:
            self.group_times_s.append(float(block[0, 0]))
            self.group_counts.append(group_count(block[:, 2:4], self.radius_m))
        self._blocks.append(block)
        self._n_rows += len(block)
        if self._n_rows >= CHUNK_ROWS:
            self._flush_rows()

    def tof(self, robots: np.ndarray, times: np.ndarray, d: np.ndarray) -> None:
        """A batch of reads: robot indices, read times (s), distances (m)."""
        if not self._tof:
            return
        self._reads.append((robots.copy(), times.copy(), d.copy()))
        self._n_reads += len(robots)
        if self._n_reads >= CHUNK_READS:
            self._flush_reads()

    # ----------------------------------------------------------------- chunks

    def _flush_rows(self) -> None:
        if self._blocks:
            np.savetxt(self._rows_fh, np.concatenate(self._blocks), fmt=list(ROBOTS_FMT), delimiter=",")
        self._blocks, self._n_rows = [], 0

    def _flush_reads(self) -> None:
        if not self._reads:
            return
        robots, times, d = (np.concatenate(parts) for parts in zip(*self._reads))
        self._reads, self._n_reads = [], 0
        order = np.argsort(robots, kind="stable")  # by robot, keeping each robot's reads in order
        starts = np.zeros(self.n + 1, dtype=np.int64)
        np.cumsum(np.bincount(robots, minlength=self.n), out=starts[1:])
        self._chunks.append(self._offset)
        for part in (starts, times[order].astype(float, copy=False), d[order].astype(float, copy=False)):
            data = np.ascontiguousarray(part).tobytes()
            self._spool.write(data)
            self._offset += len(data)

    def _robot_reads(self, fh, robot: int) -> tuple[np.ndarray, np.ndarray]:
        """One robot's (times_s, tof_m), gathered from every spooled chunk."""
        times, dists = [], []
        head = 8 * (self.n + 1)
        for offset in self._chunks:
            fh.seek(offset + 8 * robot)
            a, b = np.frombuffer(fh.read(16), dtype=np.int64).tolist()
            if a == b:
                continue
            fh.seek(offset + 8 * self.n)
            total = int(np.frombuffer(fh.read(8), dtype=np.int64)[0])
            for out, base in ((times, offset + head), (dists, offset + head + 8 * total)):
                fh.seek(base + 8 * a)
                out.append(np.frombuffer(fh.read(8 * (b - a)), dtype=float))
        if not times:
            return np.zeros(0), np.zeros(0)
        return np.concatenate(times), np.concatenate(dists)

    def _write_tof(self) -> Path:
        """``tof.npz`` from the spool: members time_s_i, tof_m_i per robot, as ``np.savez_compressed``."""
        path = self.out / "tof.npz"
        with self._spool_path.open("rb") as fh, zipfile.ZipFile(
            path, mode="w", compression=zipfile.ZIP_DEFLATED, allowZip64=True
        ) as zf:
            for i in range(self.n):
                t, d = self._robot_reads(fh, i)
                for name, arr in ((f"time_s_{i}", t), (f"tof_m_{i}", d)):
                    with zf.open(name + ".npy", "w", force_zip64=True) as member:
                        np.lib.format.write_array(member, np.asanyarray(arr), allow_pickle=True)
        return path

    def close(self) -> dict[str, Path]:
        """Write what is buffered, assemble ``tof.npz``, remove the spool; returns the files written."""
        if self.closed:
            return self.files
        self._flush_rows()
        self._rows_fh.close()
        if self._spool is not None:
            self._flush_reads()
            self._spool.close()
            self.files["tof.npz"] = self._write_tof()
            os.remove(self._spool_path)
        self.closed = True
        return self.files

    def group_series(self) -> tuple[np.ndarray, np.ndarray]:
        """(sample times in s, group count per sample), as :func:`syncsbc.measure.groups.group_series`."""
        return np.asarray(self.group_times_s, dtype=float), np.asarray(self.group_counts, dtype=int)
