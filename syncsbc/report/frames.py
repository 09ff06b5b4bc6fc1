"""Results as pandas DataFrames: a run directory's tables, a sweep store's runs (docs/results.md).

``syncsbc.RunDir(path)`` is :class:`~syncsbc.report.rundir.RunDir` (numpy views, used by the plots) with
``.frames``: ``metrics``, ``robots``, ``messages`` and ``beliefs`` as DataFrames, each read on first use
from ``NAME.parquet`` when the run was written with Parquet tables, else ``NAME.csv`` (None when the run
has no such file). ``sweep_frame(store)`` is a sweep store as one DataFrame, one row per finished run.
"""

from __future__ import annotations

from functools import cached_property
from pathlib import Path
from typing import Any, Callable

from ..core.frames import read_frame
from ..measure.records import run_records
from ..errors import UserError
from . import rundir

#: The tables of a run directory, by frame name.
TABLES = ("metrics", "robots", "messages", "beliefs")


class Frames:
    """A run's tables as DataFrames, built on first use by ``loaders[name]()`` (None: the run has none)."""

    def __init__(self, loaders: dict[str, Callable[[], Any]]):
        self._loaders = loaders

    def _get(self, name: str) -> Any:
        return self._loaders[name]()

    @cached_property
    def metrics(self) -> Any:
        """time_s and the swarm metrics (docs/metrics.md), converged 0/1."""
        return self._get("metrics")

    @cached_property
    def robots(self) -> Any:
        """One row per robot and sample: time_s, robot, x_m, y_m, theta_rad, v_mps, omega_radps, tof_m, detected."""
        return self._get("robots")

    @cached_property
    def messages(self) -> Any:
        """The message journal: time_s, event, msg_id, kind, sender, receiver, bytes, latency_s, reason, duplicate."""
        return self._get("messages")

    @cached_property
    def beliefs(self) -> Any:
        """One row per belief change: time_s, robot, P_*, I_*, b_*, s_* per class, anomaly."""
        return self._get("beliefs")


def table_path(directory: Path, name: str) -> Path | None:
    """NAME.parquet or NAME.csv in ``directory`` (Parquet first), or None."""
    for suffix in (".parquet", ".csv"):
        p = directory / f"{name}{suffix}"
        if p.is_file():
            return p
    return None


def _dir_loader(directory: Path, name: str) -> Callable[[], Any]:
    def load() -> Any:
        p = table_path(directory, name)
        if p is None:
            if name in ("metrics", "robots"):
                raise UserError(f"{name}.csv is missing", source=str(directory))
            return None
        return read_frame(p)

    return load


class RunDir(rundir.RunDir):
    """A run directory (see :class:`syncsbc.report.rundir.RunDir`) whose tables are also DataFrames."""

    @cached_property
    def frames(self) -> Frames:
        return Frames({name: _dir_loader(self.path, name) for name in TABLES})


def write_parquet(directory: str | Path, *, keep_csv: bool = True) -> list[Path]:
    """Write a run directory's CSV tables as Parquet too (NAME.parquet: for a 1000-robot run's 800k-row
    messages.csv about a tenth of the bytes and much faster to load); ``keep_csv=False`` removes the CSV
    files (plot, render and view read the CSV files). Returns the Parquet files written."""
    directory = Path(directory)
    written = []
    for name in TABLES:
        src = directory / f"{name}.csv"
        if not src.is_file():
            continue
        dst = directory / f"{name}.parquet"
        read_frame(src).to_parquet(dst, index=False)
        written.append(dst)
        if not keep_csv:
            src.unlink()
    return written


def sweep_frame(store: str | Path) -> Any:
    """A sweep store (``syncsbc sweep``) as one DataFrame: per finished run its id, seed, ``wall_time_s``,
    the varied parameters (named as in the sweep file, e.g. ``network.loss.p``) and every number of its
    summary flattened to dotted columns (``t_gt_s``, ``sync.delta_s``, ``messages.sent``, ...)."""
    import pandas as pd

    store = Path(store)
    results = store / "results.jsonl"
    if not results.is_file():
        raise UserError("not a sweep store: results.jsonl is missing", source=str(store))
    rows = []
    for r in run_records(results):
        row: dict[str, Any] = {"id": r.id, "seed": r.seed, "wall_time_s": r.wall_time_s}
        row.update(r.params)
        row.update(_flatten(r.summary))
        rows.append(row)
    frame = pd.DataFrame(rows)
    for name in frame.columns:  # numbers with gaps (a run without Δ) are float columns with NaN
        values = frame[name].dropna()
        if frame[name].dtype == object and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
            frame[name] = pd.to_numeric(frame[name], errors="coerce").astype(float)
    return frame


def _flatten(node: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested dicts -> dotted keys; lists are kept whole as cells."""
    out: dict[str, Any] = {}
    for k, v in node.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out
