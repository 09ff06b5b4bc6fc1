"""The result of one run, in memory, and how it is written as a run directory (docs/results.md)."""

from __future__ import annotations

import io
import shutil
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..core.columns import METRIC_NAMES, METRICS_COLUMNS, ROBOTS_COLUMNS
from ..measure.summary import Summary
from ..scenario import Scenario, dump_scenario


@dataclass
class Segment:
    """A stretch of the behavior schedule: from the first robot entering ``step`` to the next step."""

    behavior: str | None
    controller: str
    step: int
    start_s: float
    end_s: float | None = None
    t_gt_s: float | None = None

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass
class RunResult:
    """Everything a run produced. Arrays: ``metrics`` rows follow METRICS_COLUMNS, ``robots`` rows ROBOTS_COLUMNS;
    ``tof[i]`` is robot i's (time_s, tof_m) stream."""

    scenario: Scenario
    summary: Summary
    metrics: np.ndarray
    robots: np.ndarray
    tof: list[tuple[np.ndarray, np.ndarray]]
    segments: list[Segment]
    #: More files of the run directory: name -> bytes, or a function that writes that path.
    extra_files: dict[str, bytes | Callable[[Path], object]] = field(default_factory=dict)
    #: Files the run already wrote while it went (name -> path; syncsbc.pipeline.stream): their rows are
    #: not held in ``robots``/``tof`` (left empty), and ``write`` copies them unless they are already there.
    streamed: dict[str, Path] = field(default_factory=dict)

    @property
    def t_gt_s(self) -> float | None:
        return self.summary.t_gt_s

    def metric(self, name: str) -> np.ndarray:
        """One column of the metric samples by name (see METRICS_COLUMNS)."""
        return self.metrics[:, METRICS_COLUMNS.index(name)]

    @property
    def frames(self):
        """The run's tables as pandas DataFrames without writing files (``metrics``, ``robots``, ``messages``,
        ``beliefs``; see :class:`syncsbc.report.frames.Frames`): the columns of the files, numbers at full
        precision (the files round them to their printed digits)."""
        from ..core.frames import array_frame, read_frame

        frames = getattr(self, "_frames", None)
        if frames is None:
            frames = self._frames = _Frames({
                "metrics": lambda: array_frame(METRICS_COLUMNS, self.metrics),
                "robots": lambda: (read_frame(self.streamed["robots.csv"]) if "robots.csv" in self.streamed
                                   else array_frame(ROBOTS_COLUMNS, self.robots)),
                "messages": lambda: self._extra_frame("messages.csv"),
                "beliefs": lambda: self._extra_frame("beliefs.csv"),
            })
        return frames

    def _extra_frame(self, name: str):
        """An extra file as a DataFrame: bytes parsed; a journal writer's rows taken from the journal itself."""
        from ..core.frames import read_frame, records_frame

        data = self.extra_files.get(name)
        if data is None:
            return None
        if not callable(data):
            return read_frame(bytes(data))
        owner = getattr(data, "__self__", None)
        if name == "messages.csv" and hasattr(owner, "rows") and hasattr(owner, "write_csv"):
            from ..core.columns import MESSAGES_COLUMNS

            return records_frame(MESSAGES_COLUMNS, owner.rows())
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:  # any other writer: through a scratch file
            data(Path(tmp) / name)
            return read_frame(Path(tmp) / name)

    def write(self, out_dir: str | Path) -> Path:
        """Write the run directory; returns its path. Files: see docs/results.md."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "scenario.yaml").write_text(dump_scenario(self.scenario), encoding="utf-8")
        (out / "metrics.csv").write_text(_csv(METRICS_COLUMNS, self.metrics, _METRIC_FMT), encoding="utf-8")
        if not self._place_streamed(out, "robots.csv"):
            (out / "robots.csv").write_text(_csv(ROBOTS_COLUMNS, self.robots, _ROBOT_FMT), encoding="utf-8")
        if self.scenario.output.tof_stream and not self._place_streamed(out, "tof.npz"):
            arrays = {}
            for i, (t, d) in enumerate(self.tof):
                arrays[f"time_s_{i}"] = t
                arrays[f"tof_m_{i}"] = d
            np.savez_compressed(out / "tof.npz", **arrays)
        for name, data in self.extra_files.items():
            if callable(data):
                data(out / name)
            else:
                (out / name).write_bytes(data)
        (out / "summary.json").write_text(self.summary.dumps(), encoding="utf-8")
        return out

    def _place_streamed(self, out: Path, name: str) -> bool:
        """Whether ``name`` was streamed (then it is copied to ``out`` unless it is there already)."""
        src = self.streamed.get(name)
        if src is None:
            return False
        if Path(src).resolve() != (out / name).resolve():
            shutil.copyfile(src, out / name)
        return True


class _Frames:
    """Tables as DataFrames, each built on first use (the same attributes as syncsbc.report.frames.Frames)."""

    def __init__(self, loaders):
        self._loaders, self._cache = loaders, {}

    def __getattr__(self, name: str):
        if name.startswith("_") or name not in self._loaders:
            raise AttributeError(name)
        if name not in self._cache:
            self._cache[name] = self._loaders[name]()
        return self._cache[name]


_METRIC_FMT = ["%.4f"] + ["%.6g"] * len(METRIC_NAMES) + ["%d"]
_ROBOT_FMT = ["%.4f", "%d", "%.5f", "%.5f", "%.5f", "%.5f", "%.5f", "%.4f", "%d"]
ROBOTS_FMT = tuple(_ROBOT_FMT)  #: printf formats of robots.csv's columns


def _csv(columns, rows: np.ndarray, fmt) -> str:
    buf = io.StringIO()
    buf.write(",".join(columns) + "\n")
    if len(rows):
        np.savetxt(buf, rows, fmt=fmt, delimiter=",")
    return buf.getvalue()
