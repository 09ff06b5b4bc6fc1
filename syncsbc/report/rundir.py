"""Reading a run directory back into numpy structures (the formats are in docs/results.md).

``RunDir(path)`` needs ``summary.json``; every other file is read on first use. ``metrics.csv`` and
``robots.csv`` must exist when asked for (UserError otherwise); ``messages.csv`` and ``beliefs.csv`` are
optional and read as None when absent. Per-robot files are pivoted to (T, N) arrays, NaN where a
robot has no row at a time. In ``beliefs.csv`` a vector field (P, I, b, ...) may be one column of
';'-separated numbers, or columns ``P_0 .. P_{K-1}``, or ``P_<behavior>`` for each behavior name; either
way it becomes a (T, N, K) array, behavior-named columns in the order of ``CLASSES``.
"""

from __future__ import annotations

import csv
import json
import math
import re
import warnings
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from ..core.classes import CLASSES
from ..core.columns import BELIEFS_KEYS, BELIEFS_REQUIRED, MESSAGES_REQUIRED, METRICS_REQUIRED, ROBOTS_REQUIRED, TIME_COLUMNS
from ..errors import UserError
from ..measure.summary import Summary
from ..scenario import yamlio

DEFAULT_ARENA_M = (1.71, 1.42)
DEFAULT_RADIUS_M = 0.058


def _number(text: str) -> float:
    return math.nan if text.strip() == "" else float(text)


def read_csv(path: Path, required: tuple[str, ...] = (), numeric: tuple[str, ...] | None = None) -> dict[str, np.ndarray]:
    """A CSV with a header row -> column name -> array (float where every cell is a number or empty,
    str otherwise; a cell of ';'-separated numbers makes a float (rows, K) array). ``required`` columns
    must exist; ``numeric`` ones (default: the required ones) must hold numbers. UserError names the
    file, line and column of a problem."""
    numeric = required if numeric is None else numeric
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            header_line = fh.readline()
            try:  # fast path: an all-numeric file without gaps
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")  # "input contained no data" for a header-only file
                    data = np.loadtxt(fh, delimiter=",", ndmin=2)
            except ValueError:
                data = None
        header = [h.strip() for h in next(csv.reader([header_line]), [])] if header_line.strip() else []
        if data is not None and header and data.shape[1] in (0, len(header)):
            missing = [c for c in required if c not in header]
            if not missing:
                data = data.reshape(-1, len(header))
                return {name: data[:, j].copy() for j, name in enumerate(header)}
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except FileNotFoundError:
        raise UserError("file not found", source=str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"cannot read: {exc}", source=str(path)) from None
    if not rows:
        raise UserError("empty file, expected a header row", source=str(path))
    header = [h.strip() for h in rows[0]]
    missing = [c for c in required if c not in header]
    if missing:
        raise UserError(f"missing column(s) {', '.join(missing)}; header is {','.join(header)}", source=str(path))
    body = rows[1:]
    for i, row in enumerate(body):
        if len(row) != len(header):
            raise UserError(f"line {i + 2}: {len(row)} fields, header has {len(header)}", source=str(path))
    cols = list(zip(*body)) if body else [() for _ in header]
    return {name: _column(cols[j], name, path, numeric=name in numeric) for j, name in enumerate(header)}


def _column(cells: tuple[str, ...], name: str, path: Path, numeric: bool) -> np.ndarray:
    try:
        return np.array([_number(c) for c in cells], dtype=float)
    except ValueError:
        pass
    if cells and all(";" in c or c.strip() == "" for c in cells):
        try:
            parts = [[_number(p) for p in c.split(";")] if c.strip() else [] for c in cells]
            k = max(len(p) for p in parts)
            if all(len(p) in (0, k) for p in parts):
                return np.array([p if p else [math.nan] * k for p in parts], dtype=float)
        except ValueError:
            pass
        else:
            i = next(i for i, p in enumerate(parts) if len(p) not in (0, k))
            raise UserError(f"line {i + 2}, column {name}: {len(parts[i])} numbers, other rows have {k}", source=str(path))
    if numeric:
        for i, c in enumerate(cells):
            try:
                _number(c)
            except ValueError:
                raise UserError(f"line {i + 2}, column {name}: expected a number, got {c!r}", source=str(path)) from None
    return np.array(cells, dtype=str)


#: Largest file a run-directory reader loads whole, bytes (summary.json, scenario.yaml).
MAX_SMALL_FILE_BYTES = 16 * 1024 * 1024
#: Coordinates of robots.csv must lie within this many metres of the origin.
MAX_COORDINATE_M = 1e6


def read_json_object(path: Path) -> dict[str, Any]:
    """A JSON object from ``path``; too large, not UTF-8, not JSON or not an object is one line naming the file."""
    try:
        if path.stat().st_size > MAX_SMALL_FILE_BYTES:
            raise UserError(f"larger than {MAX_SMALL_FILE_BYTES >> 20} MiB", source=str(path))
        raw = path.read_bytes()
    except OSError as exc:
        raise UserError(f"cannot read: {exc.strerror or exc}", source=str(path)) from None
    try:
        data = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise UserError(f"line {line}: not UTF-8 text", source=str(path)) from None
    except json.JSONDecodeError as exc:
        raise UserError(f"invalid JSON at line {exc.lineno}: {exc.msg}", source=str(path)) from None
    except RecursionError:
        raise UserError("JSON nested too deeply", source=str(path)) from None
    if not isinstance(data, dict):
        raise UserError(f"expected a JSON object, got {type(data).__name__}", source=str(path))
    return data


def _check_coordinates(table: dict[str, np.ndarray], path: Path) -> None:
    for name in ("x_m", "y_m"):
        col = table[name]
        bad = ~(np.abs(col) <= MAX_COORDINATE_M) & ~np.isnan(col)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise UserError(f"line {i + 2}, column {name}: {col[i]!r} is not a position within {MAX_COORDINATE_M:g} m",
                            source=str(path))


def _check_times(table: dict[str, np.ndarray], path: Path) -> None:
    t = table["time_s"]
    if np.isnan(t).any():
        raise UserError(f"line {int(np.flatnonzero(np.isnan(t))[0]) + 2}: empty time_s", source=str(path))
    if np.any(np.diff(t) < 0):
        raise UserError(f"line {int(np.flatnonzero(np.diff(t) < 0)[0]) + 3}: time_s goes backwards", source=str(path))


def _time_alias(table: dict[str, np.ndarray], path: Path) -> dict[str, np.ndarray]:
    """Accept any of ``TIME_COLUMNS`` for the time column (read as ``time_s``); it must hold numbers."""
    name = next((c for c in TIME_COLUMNS if c in table), None)
    if name is None:
        raise UserError(f"missing column {TIME_COLUMNS[0]} (or {', '.join(TIME_COLUMNS[1:])})", source=str(path))
    if name != "time_s":
        table = {("time_s" if k == name else k): v for k, v in table.items()}
    t = table["time_s"]
    if t.dtype.kind != "f" or t.ndim != 1:
        for i, cell in enumerate(t.tolist()):
            try:
                _number(str(cell))
            except ValueError:
                raise UserError(f"line {i + 2}, column time_s: expected seconds, got {cell!r}", source=str(path)) from None
        raise UserError("column time_s: expected one number per row", source=str(path))
    if np.isnan(t).any():
        raise UserError(f"line {int(np.flatnonzero(np.isnan(t))[0]) + 2}: empty time_s", source=str(path))
    return table


@dataclass(frozen=True)
class Track:
    """Per-robot samples pivoted to a grid: time_s (T,), robot ids (N,), and per field a (T, N) or
    (T, N, K) array (NaN where missing). Field units are those of the CSV columns."""

    time_s: np.ndarray
    robots: np.ndarray
    fields: dict[str, np.ndarray]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.fields[name]

    def __contains__(self, name: object) -> bool:
        return name in self.fields

    def index_at(self, t_s: float) -> int:
        """Index of the last sample at or before t_s (0 if t_s precedes all samples)."""
        return max(0, int(np.searchsorted(self.time_s, t_s, side="right")) - 1)


_VECTOR_COLUMN = re.compile(r"^(?P<base>[A-Za-z]+)(?:_(?P<idx>\d+)|\[(?P<idx2>\d+)\]|_(?P<beh>[a-z_]+))$")


def _group_vectors(table: dict[str, np.ndarray], keep: set[str]) -> dict[str, np.ndarray]:
    """Gather columns P_0, P_1 / P[0] / P_aggregation, ... into one (rows, K) array named P."""
    groups: dict[str, list[tuple[int, str]]] = {}
    for name in table:
        m = _VECTOR_COLUMN.match(name)
        if name in keep or not m:
            continue
        if m["beh"] is not None:
            if m["beh"] not in CLASSES:
                continue
            order = CLASSES.index(m["beh"])
        else:
            order = int(m["idx"] if m["idx"] is not None else m["idx2"])
        groups.setdefault(m["base"], []).append((order, name))
    out = {k: v for k, v in table.items()}
    for base, members in groups.items():
        if base in out or any(table[c].dtype.kind != "f" or table[c].ndim != 1 for _, c in members):
            continue
        members.sort()
        out[base] = np.stack([table[c] for _, c in members], axis=1)
        for _, c in members:
            del out[c]
    return out


def pivot(table: dict[str, np.ndarray], skip: tuple[str, ...] = ("time_s", "robot")) -> Track:
    """Rows of (time_s, robot, field...) -> a Track with (T, N[, K]) arrays."""
    times, ti = np.unique(table["time_s"], return_inverse=True)
    robot_col = table["robot"]
    if np.isnan(robot_col).any():
        raise UserError("empty robot id")
    robots, ri = np.unique(robot_col.astype(np.int64), return_inverse=True)
    fields = {}
    for name, col in table.items():
        if name in skip:
            continue
        if col.dtype.kind == "f":
            grid = np.full((len(times), len(robots), *col.shape[1:]), np.nan)
        else:
            grid = np.full((len(times), len(robots), *col.shape[1:]), "", dtype=col.dtype)
        grid[ti, ri] = col
        fields[name] = grid
    return Track(time_s=times, robots=robots, fields=fields)


class RunDir:
    """A run directory on disk, read lazily. ``path``: the directory; ``summary``: summary.json, typed
    (:class:`~syncsbc.measure.summary.Summary`; a hand-made file may leave fields out)."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        if not self.path.is_dir():
            raise UserError("run directory not found", source=str(self.path))
        summary_path = self.path / "summary.json"
        if not summary_path.is_file():
            raise UserError("not a run directory: summary.json is missing", source=str(self.path))
        self.summary: Summary = Summary.from_json(read_json_object(summary_path), source=str(summary_path))

    @property
    def name(self) -> str:
        return self.path.name

    def has(self, filename: str) -> bool:
        return (self.path / filename).is_file()

    # ------------------------------------------------------------------ scenario facts

    @cached_property
    def scenario(self) -> dict[str, Any]:
        """scenario.yaml as a plain dict ({} when absent)."""
        p = self.path / "scenario.yaml"
        if not p.is_file():
            return {}
        data = yamlio.read_file(p)
        return data if isinstance(data, dict) else {}

    def _scenario_value(self, *keys: str) -> Any:
        node: Any = self.scenario
        for k in keys:
            if not isinstance(node, dict) or k not in node:
                return None
            node = node[k]
        return node

    @property
    def arena_m(self) -> tuple[float, float]:
        """(width, height) of the arena, metres: from summary.json, else scenario.yaml, else the default."""
        w, h = self.summary.arena_w_m, self.summary.arena_h_m
        if w is None or h is None:
            w, h = self._scenario_value("arena", "width_m"), self._scenario_value("arena", "height_m")
        if w is None or h is None:
            return DEFAULT_ARENA_M
        return self._length(w, "arena_w_m"), self._length(h, "arena_h_m")

    def _length(self, value: Any, field: str) -> float:
        """A positive finite size, metres (a size outside (0, 1e6] is a UserError naming the field)."""
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value <= 1e6:
            raise UserError(f"expected a size in metres, got {value!r:.40}", source=str(self.path / "summary.json"), field=field)
        return float(value)

    def _seconds(self, value: Any, field: str) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
            raise UserError(f"expected seconds, got {value!r:.40}", source=str(self.path / "summary.json"), field=field)
        return float(value)

    @property
    def robot_radius_m(self) -> float:
        r = self._scenario_value("robots", "radius_m")
        if r is None:
            return DEFAULT_RADIUS_M
        if isinstance(r, bool) or not isinstance(r, (int, float)) or not 0 < r <= 1e3:
            raise UserError(f"expected a radius in metres, got {r!r:.40}", source=str(self.path / "scenario.yaml"), field="robots.radius_m")
        return float(r)

    @property
    def duration_s(self) -> float:
        d = self.summary.duration_s
        if d is None:
            t = self.metrics["time_s"]
            return float(t[-1]) if len(t) else 0.0
        return self._seconds(d, "duration_s")

    @property
    def segments(self) -> list[dict[str, Any]]:
        """Behavior segments ({behavior, controller, start_s, end_s, t_gt_s}); one covering the run when absent."""
        summary = self.summary
        if summary.segments:
            for i, s in enumerate(summary.segments):
                for key in ("start_s", "end_s", "t_gt_s"):
                    if getattr(s, key) is not None:
                        self._seconds(getattr(s, key), f"segments.{i}.{key}")
            return [s.to_json() for s in summary.segments]
        return [
            {
                "behavior": summary.behavior,
                "controller": summary.controller,
                "start_s": 0.0,
                "end_s": summary.duration_s,
                "t_gt_s": summary.t_gt_s,
            }
        ]

    def segment_at(self, t_s: float) -> dict[str, Any]:
        """The segment running at time t_s, seconds."""
        segs = self.segments
        for seg in reversed(segs):
            if t_s >= float(seg.get("start_s") or 0.0):
                return seg
        return segs[0]

    # ------------------------------------------------------------------ tables

    @cached_property
    def metrics(self) -> dict[str, np.ndarray]:
        """metrics.csv: column -> (T,) array (time_s seconds, metric values, converged 0/1 if present)."""
        p = self.path / "metrics.csv"
        table = read_csv(p, required=METRICS_REQUIRED)
        _check_times(table, p)
        return table

    @cached_property
    def robots(self) -> Track:
        """robots.csv as a Track: x_m, y_m, theta_rad, v_mps, omega_radps, tof_m, detected, each (T, N)."""
        p = self.path / "robots.csv"
        table = read_csv(p, required=ROBOTS_REQUIRED)
        _check_times(table, p)
        _check_coordinates(table, p)
        try:
            return pivot(table)
        except UserError as exc:
            raise UserError(str(exc), source=str(p)) from None

    @cached_property
    def messages(self) -> dict[str, np.ndarray] | None:
        """messages.csv as columns (time_s, event, msg_id, kind, sender, receiver, bytes, latency_s, reason, ...),
        sorted by time (an older file's ``t_s`` column is read as ``time_s``), or None when the run has none."""
        p = self.path / "messages.csv"
        if not p.is_file():
            return None
        table = _time_alias(read_csv(p, required=MESSAGES_REQUIRED, numeric=()), p)
        order = np.argsort(table["time_s"], kind="stable")
        return {k: v[order] for k, v in table.items()}

    @cached_property
    def beliefs(self) -> Track | None:
        """beliefs.csv as a Track (vector fields as (T, N, K)), or None when the run has none."""
        p = self.path / "beliefs.csv"
        if not p.is_file():
            return None
        table = _time_alias(read_csv(p, required=BELIEFS_REQUIRED), p)
        _check_times(table, p)
        try:
            return pivot(_group_vectors(table, keep=set(BELIEFS_KEYS)))
        except UserError as exc:
            raise UserError(str(exc), source=str(p)) from None
