"""``syncsbc view``: a run directory (or a sweep store) as one self-contained, interactive HTML page.

The page embeds its data (JSON, big arrays as base64 little-endian typed arrays) and its script and
style (``report/viewer/``); it needs no server and no network. What it shows is in docs/results.md.

What must be thinned to stay within the page's budget is thinned here, and the page says so:

* robot samples: at most ``MAX_TRACK_CELLS`` (samples x robots); every k-th robots.csv sample beyond;
* message links drawn in the arena: at most ``MAX_LINKS`` journal rows (deliveries and drops), evenly;
  the rate and latency panels are computed from every row;
* belief rows: at most ``MAX_BELIEF_ROWS``; beyond, only the rows where a robot's b or s changes.
"""

from __future__ import annotations

import base64
import json
import math
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..core.classes import CLASSES
from ..core.columns import METRIC_NAMES
from ..errors import UserError
from .faults import fault_windows
from .rundir import RunDir
from .sensing import first_tof_times

MAX_TRACK_CELLS = 1_500_000
MAX_LINKS = 150_000
MAX_BELIEF_ROWS = 200_000
MAX_METRIC_POINTS = 20_000
#: Most rate/latency bins; the bin is 1 s unless the run is longer than this many seconds.
MAX_BINS = 600
#: Journal events that are a copy reaching its receiver / not reaching it.
DELIVER_EVENTS = ("deliver", "delivered", "receive", "received", "recv", "rx")
DROP_EVENTS = ("drop", "dropped", "lost")


def _b64(a: np.ndarray, dtype: str) -> str:
    return base64.b64encode(np.ascontiguousarray(a, dtype=np.dtype(dtype).newbyteorder("<")).tobytes()).decode("ascii")


def _finite(x: Any) -> Any:
    """JSON-safe: NaN/inf -> None, numpy scalars -> Python ones, recursively."""
    if isinstance(x, dict):
        return {str(k): _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(float(x)) else None
    if isinstance(x, np.integer):
        return int(x)
    return x


def _classes(v: np.ndarray) -> np.ndarray:
    """(rows, K) belief vectors (0/1 or weights) -> class index of the largest entry above 0.5, -1 if none."""
    if v.ndim != 2 or v.shape[1] == 0:
        return np.full(len(v), -1, dtype=np.int8)
    filled = np.where(np.isfinite(v), v, -np.inf)
    idx = np.argmax(filled, axis=1)
    top = filled[np.arange(len(v)), idx]
    return np.where(top > 0.5, idx, -1).astype(np.int8)


# ---------------------------------------------------------------------------------------------- parts


def _track(run: RunDir, notes: list[str]) -> tuple[dict[str, Any], np.ndarray, np.ndarray]:
    tr = run.robots
    t_all = tr.time_s
    n = len(tr.robots)
    stride = max(1, math.ceil(len(t_all) * n / MAX_TRACK_CELLS))
    keep = np.arange(0, len(t_all), stride)
    if stride > 1:
        notes.append(f"robot positions: every {stride}th robots.csv sample ({len(keep)} of {len(t_all)}), "
                     f"to stay within {MAX_TRACK_CELLS:,} robot samples")
    t = t_all[keep]

    def field(name: str, default: float = math.nan) -> np.ndarray:
        a = tr[name][keep] if name in tr else np.full((len(keep), n), default)
        return a.reshape(-1)

    x, y = field("x_m"), field("y_m")
    tof = field("tof_m")
    # robots.csv carries the sensor's range in tof_m before a robot's first reading: no ray until then.
    first_read = first_tof_times(run, tr.robots)
    placeholder = t[:, None] < first_read[None, :]
    tof = np.where(placeholder.reshape(-1), np.nan, tof)
    groups = _groups(x.reshape(len(t), n), y.reshape(len(t), n), _radio_radius(run))
    data = {
        "t": _b64(t, "f8"), "T": len(t), "robots": [int(r) for r in tr.robots],
        "x": _b64(x, "f4"), "y": _b64(y, "f4"), "th": _b64(field("theta_rad"), "f4"),
        "v": _b64(field("v_mps"), "f4"), "tof": _b64(tof, "f4"),
        "det": _b64(np.nan_to_num(field("detected", 0.0)) > 0.5, "u1"),
        "group": _b64(groups.reshape(-1), "u2"),
    }
    return data, t, groups


def _radio_radius(run: RunDir) -> float | None:
    groups = run.summary.groups
    r = groups.radius_m if groups is not None else None
    if r is None:
        r = run._scenario_value("network", "radius_m")
    return None if r is None else float(r)


def _groups(x: np.ndarray, y: np.ndarray, radius_m: float | None) -> np.ndarray:
    """(T, N) radio-group label per robot and sample (0 = the largest group), nominal radius."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from ..net.graph import radius_pairs

    t_n, n = x.shape
    out = np.zeros((t_n, n), dtype=np.uint16)
    if radius_m is None or n < 2:
        return out
    for k in range(t_n):
        pos = np.c_[x[k], y[k]]
        ok = np.isfinite(pos).all(axis=1)
        if not ok.all():
            pos = np.where(ok[:, None], pos, 1e9 + np.arange(n)[:, None] * 1e6)
        pairs, _ = radius_pairs(pos, radius_m)
        g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
        _, labels = connected_components(g, directed=False)
        sizes = np.bincount(labels)
        rank = np.empty_like(sizes)
        rank[np.argsort(-sizes, kind="stable")] = np.arange(len(sizes))
        out[k] = rank[labels]
    return out


def _metrics(run: RunDir, notes: list[str], track_t: np.ndarray, groups: np.ndarray) -> dict[str, Any]:
    m = run.metrics
    t = m["time_s"]
    stride = max(1, math.ceil(len(t) / MAX_METRIC_POINTS))
    if stride > 1:
        notes.append(f"metrics: every {stride}th sample")
    sel = slice(None, None, stride)
    out = {"t": [round(float(v), 4) for v in t[sel]],
           "series": {name: _finite(m[name][sel].tolist()) for name in METRIC_NAMES if name in m}}
    if "converged" in m:
        out["converged"] = [int(v > 0.5) for v in m["converged"][sel]]
    out["groups_t"] = [round(float(v), 4) for v in track_t]
    out["groups"] = [int(g.max()) + 1 for g in groups] if groups.size else []
    return out


def _beliefs(run: RunDir, notes: list[str]) -> dict[str, Any] | None:
    p = run.path / "beliefs.csv"
    if not p.is_file():
        return None
    from .rundir import _group_vectors, _time_alias, read_csv

    table = _group_vectors(_time_alias(read_csv(p, required=("robot",)), p), keep={"time_s", "robot"})
    t, robot = table["time_s"], table["robot"].astype(np.int64)
    rows = len(t)
    b = _classes(table["b"]) if "b" in table and table["b"].ndim == 2 else np.full(rows, -1, np.int8)
    s = _classes(table["s"]) if "s" in table and table["s"].ndim == 2 else np.full(rows, -1, np.int8)
    P = table["P"] if "P" in table and table["P"].ndim == 2 else np.full((rows, len(CLASSES)), np.nan)
    keep = np.arange(rows)
    if rows > MAX_BELIEF_ROWS:
        order = np.lexsort((t, robot))
        changed = np.ones(rows, bool)
        same_robot = robot[order][1:] == robot[order][:-1]
        changed[order[1:]] = ~same_robot | (b[order][1:] != b[order][:-1]) | (s[order][1:] != s[order][:-1])
        keep = np.flatnonzero(changed)
        notes.append(f"beliefs: the {len(keep):,} rows where b or s changes, of {rows:,}")
    k = P.shape[1] if P.ndim == 2 else 0
    return {"n": len(keep), "t": _b64(t[keep], "f8"), "robot": _b64(robot[keep], "i4"), "b": _b64(b[keep], "i1"),
            "s": _b64(s[keep], "i1"), "K": k, "P": _b64(P[keep].reshape(-1), "f4"),
            "anomaly": _b64(table["anomaly"][keep], "f4") if "anomaly" in table and table["anomaly"].dtype.kind == "f" else None}


def _messages(run: RunDir, notes: list[str]) -> dict[str, Any] | None:
    msgs = run.messages
    if msgs is None or "event" not in msgs:
        return None
    t = msgs["time_s"]
    ev = np.char.lower(msgs["event"].astype(str))
    reason = msgs["reason"].astype(str) if "reason" in msgs else np.full(len(t), "", dtype=str)
    kind = msgs["kind"].astype(str) if "kind" in msgs else np.full(len(t), "", dtype=str)
    lat = msgs["latency_s"] if "latency_s" in msgs and msgs["latency_s"].dtype.kind == "f" else np.full(len(t), np.nan)
    sender = msgs["sender"] if "sender" in msgs and msgs["sender"].dtype.kind == "f" else np.full(len(t), np.nan)
    receiver = msgs["receiver"] if "receiver" in msgs and msgs["receiver"].dtype.kind == "f" else np.full(len(t), np.nan)
    is_send = ev == "send"
    is_del = np.isin(ev, DELIVER_EVENTS)
    is_drop = np.isin(ev, DROP_EVENTS)
    reasons = sorted({r for r in reason[is_drop].tolist() if r} | ({"unknown"} if (is_drop & (reason == "")).any() else set()))
    kinds = sorted(set(kind.tolist()) - {""})

    # rates and latency percentiles from every row
    duration = max(run.duration_s, float(t.max()) if len(t) else 0.0, 1e-9)
    bin_s = max(1.0, math.ceil(duration / MAX_BINS))
    nb = max(1, math.ceil(duration / bin_s))
    edges = np.arange(nb + 1) * bin_s

    def hist(mask: np.ndarray) -> list[int]:
        return np.histogram(t[mask], bins=edges)[0].astype(int).tolist()

    dropped = {r: hist(is_drop & ((reason == r) | ((reason == "") & (r == "unknown")))) for r in reasons}
    pct: dict[str, list[float | None]] = {"p50": [], "p95": [], "p99": []}
    dt, dl = t[is_del], lat[is_del]
    order = np.argsort(dt, kind="stable")
    dt, dl = dt[order], dl[order]
    bounds = np.searchsorted(dt, edges)
    for i in range(nb):
        chunk = dl[bounds[i]:bounds[i + 1]]
        chunk = chunk[np.isfinite(chunk)]
        for q, key in ((50, "p50"), (95, "p95"), (99, "p99")):
            pct[key].append(float(np.percentile(chunk, q)) if len(chunk) else None)
    rates = {"bin_s": bin_s, "sent": hist(is_send), "delivered": hist(is_del), "dropped": dropped, **pct}

    # links: deliveries and drops with both ends known
    link = (is_del | is_drop) & np.isfinite(sender) & np.isfinite(receiver)
    idx = np.flatnonzero(link)
    total = len(idx)
    if total > MAX_LINKS:
        idx = idx[np.linspace(0, total - 1, MAX_LINKS).round().astype(int)]
        notes.append(f"message links: {len(idx):,} of {total:,} journal rows drawn (evenly spaced); "
                     "rates and latencies use every row")
    code = np.zeros(len(idx), dtype=np.int8)  # 0 delivered, 1+i dropped for reasons[i]
    for i, r in enumerate(reasons):
        code[(is_drop[idx]) & ((reason[idx] == r) | ((reason[idx] == "") & (r == "unknown")))] = i + 1
    kind_idx = np.array([kinds.index(k) if k in kinds else -1 for k in kind[idx].tolist()], dtype=np.int8) if len(idx) else np.zeros(0, np.int8)
    links = {"n": len(idx), "total": total, "t": _b64(t[idx], "f8"), "snd": _b64(sender[idx], "i4"),
             "rcv": _b64(receiver[idx], "i4"), "code": _b64(code, "i1"), "kind": _b64(kind_idx, "i1"),
             "lat": _b64(lat[idx], "f4")}
    return {"reasons": reasons, "kinds": kinds, "rates": rates, "links": links}


def _sync(run: RunDir) -> list[dict[str, Any]]:
    """Per segment of summary.json's sync block: behavior, start, t_GT, per-robot t_b and t* (sync instants), Δ."""
    out = []
    for s in run.summary.sync_segments():
        out.append(_finite({
            "behavior": s.behavior, "start_s": s.start_s, "t_gt_s": s.t_gt_s, "t_end_s": s.t_end,
            "t_b": s.t_b or [], "t_star": s.t_star or [], "delta_s": s.delta_s, "delta_censored": s.delta_censored,
            "concluded": s.concluded, "n_robots": s.n_robots,
        }))
    return out


# ---------------------------------------------------------------------------------------------- page


def run_payload(run: RunDir) -> dict[str, Any]:
    """Everything the run page draws, JSON-ready (typed arrays as base64)."""
    notes: list[str] = []
    track, track_t, groups = _track(run, notes)
    msgs = _messages(run, notes)
    summary = run.summary
    msgs_block = summary.messages
    meta = _finite({
        "name": summary.name or run.name, "dir": str(run.path), "seed": summary.seed,
        "robots": len(track["robots"]) if summary.robots is None else summary.robots, "duration_s": run.duration_s,
        "arena_m": list(run.arena_m), "robot_radius_m": run.robot_radius_m, "radio_m": _radio_radius(run),
        "protocol": summary.protocol, "segments": run.segments, "t_gt_s": summary.t_gt_s,
        "behaviors": list(CLASSES), "description": run.scenario.get("description"),
        "messages": {k: None if msgs_block is None else msgs_block.to_json()[k] for k in
                     ("sent", "delivered", "dropped_total", "delivery_ratio", "latency_s")},
    })
    return {"kind": "run", "meta": meta, "notes": notes, "track": track,
            "metrics": _metrics(run, notes, track_t, groups), "beliefs": _beliefs(run, notes), "messages": msgs,
            "faults": _finite(fault_windows(run)), "sync": _sync(run),
            "budget": {"track_cells": MAX_TRACK_CELLS, "links": MAX_LINKS, "belief_rows": MAX_BELIEF_ROWS}}


def _template(name: str) -> str:
    return resources.files("syncsbc.report").joinpath("viewer", name).read_text(encoding="utf-8")


def page(payload: dict[str, Any], title: str) -> str:
    """The HTML page: template with the style, the script and the data inlined."""
    data = json.dumps(payload, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    html = _template("view.html")
    for key, value in (("STYLE", _template("view.css")), ("SCRIPT", _template("view.js")),
                       ("TITLE", _escape(title)), ("DATA", data)):
        html = html.replace("{{" + key + "}}", value, 1)
    return html


def _escape(s: str) -> str:
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def is_sweep_store(path: Path) -> bool:
    return (path / "results.jsonl").is_file() or (path / "sweep.json").is_file()


def write_run_view(run: RunDir | str | Path, out: str | Path | None = None, *, back: str | None = None) -> Path:
    """Write RUN_DIR's page (default RUN_DIR/view.html) and return its path. ``back``: a link to a sweep page."""
    run = run if isinstance(run, RunDir) else RunDir(run)
    out = Path(out) if out is not None else run.path / "view.html"
    payload = run_payload(run)
    if back:
        payload["back"] = back
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(page(payload, f"syncsbc view: {payload['meta']['name']}"), encoding="utf-8")
    return out


def sweep_payload(store: Path, pages: dict[str, str]) -> dict[str, Any]:
    """The sweep page's table: one row per finished run (id, seed, parameters, metrics), and its page link."""
    from ..measure.records import run_records

    meta = {}
    if (store / "sweep.json").is_file():
        try:
            meta = json.loads((store / "sweep.json").read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise UserError(f"invalid JSON at line {exc.lineno}: {exc.msg}", source=str(store / "sweep.json")) from None
    records = run_records(store / "results.jsonl")
    param_keys = list(meta.get("param_keys") or sorted({k for r in records for k in r.params}))
    metrics = list(meta.get("metrics") or ["t_gt_s", "sync.delta_s", "messages.sent"])
    columns = ["id", "seed", *param_keys, *metrics, "wall_time_s"]
    rows = []
    for r in records:
        rows.append(_finite([r.id, r.seed, *(r.params.get(k) for k in param_keys),
                             *(r.value(m) for m in metrics), r.wall_time_s]) + [pages.get(r.id)])
    return {"kind": "sweep", "meta": {"name": meta.get("name", store.name), "dir": str(store),
                                       "source": meta.get("source"), "runs_planned": len(meta.get("runs") or []),
                                       "runs_finished": len(records)},
            "columns": columns, "rows": rows}


def write_sweep_view(store: str | Path, out: str | Path | None = None) -> Path:
    """Write a sweep store's page (default STORE/view.html): a table of its runs; each run kept with
    ``--keep-runs`` (STORE/runs/ID) also gets its own page beside it, in ``<out stem>-runs/ID.html``, opened
    by clicking its row."""
    store = Path(store)
    out = Path(out) if out is not None else store / "view.html"
    run_pages_dir = out.parent / f"{out.stem}-runs"
    pages: dict[str, str] = {}
    runs_dir = store / "runs"
    if runs_dir.is_dir():
        for d in sorted(runs_dir.iterdir()):
            if (d / "summary.json").is_file():
                write_run_view(d, run_pages_dir / f"{d.name}.html", back=f"../{out.name}")
                pages[d.name] = f"{run_pages_dir.name}/{d.name}.html"
    payload = sweep_payload(store, pages)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(page(payload, f"syncsbc sweep: {payload['meta']['name']}"), encoding="utf-8")
    return out


def write_view(path: str | Path, out: str | Path | None = None) -> Path:
    """A run directory's or a sweep store's page; returns the HTML file's path."""
    path = Path(path)
    if not path.is_dir():
        raise UserError("not found: expected a run directory or a sweep store", source=str(path))
    if is_sweep_store(path):
        return write_sweep_view(path, out)
    return write_run_view(path, out)
