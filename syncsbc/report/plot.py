"""A run's time series as one figure: the five swarm metrics with their convergence bands, the converged
stretches shaded and t_GT marked per segment; below them, when the run has them, message rates by event
and drop reason and delivery latency (messages.csv), each robot's internal belief b and synchronized
belief s with the sync instants and Δ, and P (beliefs.csv). Fault windows are shaded on every panel."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
from matplotlib.ticker import FuncFormatter, MaxNLocator  # noqa: E402

from ..core.classes import CLASSES  # noqa: E402
from ..errors import UserError  # noqa: E402
from ..measure.bands import Bands, load_bands  # noqa: E402
from ..measure.metrics import METRIC_NAMES  # noqa: E402
from ..measure.summary import SyncSegment  # noqa: E402
from .faults import FAULT_COLORS, FAULT_NAMES  # noqa: E402
from .rundir import RunDir  # noqa: E402

#: One colour per behavior, shared by plots and animations.
BEHAVIOR_COLORS = {"aggregation": "#1f77b4", "cyclic_pursuit": "#2ca02c", "dispersal": "#d62728"}
NO_BELIEF_COLOR = "#e6e6e6"
CONVERGED_COLOR = "#f6c141"

METRIC_LABELS = {
    "scatter": "scatter",
    "radial_variance": "radial variance",
    "average_speed": "avg speed (m/s)",
    "angular_momentum": "ang. momentum (m/s)",
    "group_rotation": "group rotation (m/s)",
}


def run_bands(run: RunDir) -> Bands | None:
    """The bands the run was scored with (scenario.yaml metrics.bands), or None if they cannot be found."""
    spec = (run.scenario.get("metrics") or {}).get("bands", "builtin")
    try:
        return load_bands(spec)
    except UserError:
        return None


def _segments_decor(ax, run: RunDir, label: bool) -> None:
    segs = run.segments
    for i, seg in enumerate(segs):
        start = float(seg.get("start_s") or 0.0)
        if i > 0:
            ax.axvline(start, color="0.3", ls="--", lw=0.8)
        t_gt = seg.get("t_gt_s")
        if t_gt is not None:
            ax.axvline(t_gt, color="k", lw=1.2)
        if label:
            name = seg.get("behavior") or "no behavior"
            ctrl = seg.get("controller")
            text = f"{name} ({ctrl})" if ctrl else name
            if t_gt is not None:
                text += f"  t_GT = {t_gt:.1f} s"
            ax.text(start, 1.02, " " + text, transform=ax.get_xaxis_transform(), fontsize=8, va="bottom",
                    color=BEHAVIOR_COLORS.get(seg.get("behavior"), "0.2"))


def _shade_converged(ax, t: np.ndarray, converged: np.ndarray | None) -> None:
    if converged is None or not len(t):
        return
    ax.fill_between(t, 0, 1, where=converged > 0.5, step="post", color=CONVERGED_COLOR, alpha=0.3,
                    transform=ax.get_xaxis_transform(), lw=0)


def _band_decor(ax, run: RunDir, bands: Bands | None, metric: str) -> None:
    """Shade each segment's band of ``metric`` (both signs for an |value| band), keeping finite edges in view."""
    if bands is None:
        return
    shaded = []  # (start_s, end_s, lo, hi, colour)
    for seg in run.segments:
        behavior = seg.get("behavior")
        if behavior not in bands or metric not in bands[behavior].bands:
            continue
        band = bands[behavior].bands[metric]
        start = float(seg.get("start_s") or 0.0)
        end = float(seg["end_s"]) if seg.get("end_s") is not None else run.duration_s
        colour = BEHAVIOR_COLORS.get(behavior, "0.5")
        if band.abs:
            lo = max(band.lo, 0.0)
            shaded += [(start, end, lo, band.hi, colour), (start, end, -band.hi, -lo, colour)]
        else:
            shaded.append((start, end, band.lo, band.hi, colour))
    if not shaded:
        return
    y0, y1 = ax.get_ylim()
    edges = [e for s in shaded for e in s[2:4] if np.isfinite(e)]
    y0, y1 = min([y0, *edges]), max([y1, *edges])
    pad = 0.05 * ((y1 - y0) or 1.0)
    y0, y1 = y0 - pad, y1 + pad
    for start, end, lo, hi, colour in shaded:
        lo, hi = np.clip([lo, hi], y0, y1)  # open ends reach the edge of the view
        ax.fill_between([start, end], [lo, lo], [hi, hi], color=colour, alpha=0.15, lw=0)
    ax.set_ylim(y0, y1)


def _rate_panel(ax, run: RunDir) -> None:
    msgs = run.messages
    t = msgs["time_s"]
    dur = max(run.duration_s, float(t.max()) if len(t) else 0.0, 1e-9)
    edges = np.arange(0.0, dur + 1.0, 1.0)
    events = msgs["event"].astype(str)
    reasons = msgs["reason"].astype(str) if "reason" in msgs else np.full(len(t), "", dtype=str)
    for ev in sorted(set(events.tolist())):
        if ev == "drop" and (reasons[events == ev] != "").any():
            for r in sorted(set(reasons[events == ev].tolist())):
                counts, _ = np.histogram(t[(events == ev) & (reasons == r)], bins=edges)
                ax.stairs(counts, edges, lw=1, label=f"drop: {r or 'unknown'}")
            continue
        counts, _ = np.histogram(t[events == ev], bins=edges)
        ax.stairs(counts, edges, lw=1, label=str(ev))
    ax.set_ylabel("messages / s", fontsize=8)
    if len(t):
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)


def _latency_panel(ax, run: RunDir) -> None:
    msgs = run.messages
    t = msgs["time_s"]
    lat = msgs.get("latency_s")
    if lat is not None and lat.dtype.kind == "f" and np.isfinite(lat).any():
        ok = np.isfinite(lat)
        ms = lat[ok] * 1e3
        ax.plot(t[ok], ms, ".", ms=2, alpha=0.5, color="0.3", label="one delivery")
        if np.ptp(ms) < 1e-3:  # a constant latency (up to float rounding): centre it in a 2 ms window
            ax.set_ylim(ms.mean() - 1.0, ms.mean() + 1.0)
        ax.ticklabel_format(axis="y", useOffset=False)
        p50, p95, p99 = np.percentile(ms, [50, 95, 99])
        for q, v, ls in (("p50", p50, "-"), ("p95", p95, "--"), ("p99", p99, ":")):
            ax.axhline(v, color="#d62728", lw=0.8, ls=ls, label=f"{q} {v:.1f} ms")
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    else:
        ax.text(0.5, 0.5, "no delivery latencies", transform=ax.transAxes, ha="center", va="center")
    ax.set_ylabel("latency (ms)", fontsize=8)


def belief_classes(beliefs) -> np.ndarray | None:
    """(T, N) class index per robot and time (-1: none) from beliefs' b (or, failing that, I or P)."""
    for name, threshold in (("b", 0.5), ("I", None), ("P", None)):
        if name not in beliefs:
            continue
        x = beliefs[name]
        if x.dtype.kind in "US":
            return np.vectorize(lambda s: CLASSES.index(s) if s in CLASSES else -1, otypes=[int])(x)
        if x.ndim == 3:
            valid = np.isfinite(x).all(axis=-1)
            filled = np.where(np.isfinite(x), x, -np.inf)
            idx = np.argmax(filled, axis=-1)
            if threshold is not None:
                valid &= np.take_along_axis(filled, idx[..., None], -1)[..., 0] > threshold
            return np.where(valid, idx, -1)
        if name == "b":  # scalar class index
            return np.where(np.isfinite(x) & (x >= 0), np.nan_to_num(x, nan=-1), -1).astype(int)
    return None


def forward_fill(x: np.ndarray) -> np.ndarray:
    """``x`` (T, ...) with every NaN replaced by the last finite value before it along time (axis 0).

    Beliefs are step functions logged per robot at that robot's own event times, so on the run's
    common time grid a robot's cell is empty between its rows: it holds its last value there.
    """
    x = np.array(x, dtype=float, copy=True)
    if x.ndim == 0 or len(x) == 0:
        return x
    flat = x.reshape(len(x), -1)
    have = np.isfinite(flat)
    last = np.where(have, np.arange(len(x))[:, None], 0)
    np.maximum.accumulate(last, axis=0, out=last)
    filled = flat[last, np.arange(flat.shape[1])[None, :]]
    started = np.maximum.accumulate(have, axis=0)
    return np.where(started, filled, np.nan).reshape(x.shape)


class _Filled:
    """A beliefs Track whose float fields are forward-filled along time (see :func:`forward_fill`)."""

    def __init__(self, track):
        self.time_s, self.robots = track.time_s, track.robots
        self.fields = {k: forward_fill(v) if v.dtype.kind == "f" else v for k, v in track.fields.items()}

    def __contains__(self, name: str) -> bool:
        return name in self.fields

    def __getitem__(self, name: str) -> np.ndarray:
        return self.fields[name]


def _belief_lane(ax, run: RunDir, beliefs, field: str, sync: list[SyncSegment]) -> None:
    """One robot per row, coloured by its belief ``field`` (b or s) over time; for s, each robot's sync
    instant t* marked and Δ (first to last t*) annotated; for b, each robot's formation time t_b."""
    classes = belief_classes(_Only(beliefs, field))
    t = beliefs.time_s
    robots = beliefs.robots
    if classes is not None and len(t):
        cmap = ListedColormap([NO_BELIEF_COLOR, *(BEHAVIOR_COLORS[b] for b in CLASSES)])
        t_edges = np.append(t, max(run.duration_s, t[-1]))  # each row holds until the next
        r_edges = np.arange(len(robots) + 1) - 0.5
        ax.pcolormesh(t_edges, r_edges, classes.T + 1, cmap=cmap, vmin=-0.5, vmax=len(CLASSES) + 0.5, shading="flat")
        ax.set_ylim(r_edges[-1], r_edges[0])
    ax.yaxis.set_major_locator(MaxNLocator(nbins=min(8, max(1, len(robots))), integer=True))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _pos: str(int(robots[int(v)])) if 0 <= int(v) < len(robots) and v == int(v) else ""))
    ax.set_ylabel(f"{field} per robot", fontsize=8)
    handles = [plt.Rectangle((0, 0), 1, 1, color=BEHAVIOR_COLORS[b]) for b in CLASSES]
    labels = [b.replace("_", " ") for b in CLASSES]
    handles.append(plt.Rectangle((0, 0), 1, 1, facecolor=NO_BELIEF_COLOR, edgecolor="0.6"))
    labels.append("no belief yet")
    row = {int(r): j for j, r in enumerate(robots)}
    for seg in sync:
        key = "t_star" if field == "s" else "t_b"
        times = [(row[i], v) for i, v in enumerate(getattr(seg, key) or []) if v is not None and i in row]
        if not times:
            continue
        ys, xs = zip(*times)
        if field == "s":
            h = ax.scatter(xs, ys, marker="v", s=22, color="k", zorder=4)
            first, last = min(xs), max(xs)
            delta = seg.delta_s
            text = "Δ n/a" if delta is None else f"Δ = {delta:.2f} s" + (" (censored)" if seg.delta_censored else "")
            y = -0.5 - 0.02 * len(robots)
            ax.annotate("", xy=(first, y), xytext=(last, y), annotation_clip=False,
                        arrowprops=dict(arrowstyle="|-|", color="k", lw=1, shrinkA=0, shrinkB=0, mutation_scale=3))
            ax.text(last, y, f"  {text}", fontsize=8, va="center", ha="left", clip_on=False)
            if "sync instant t*" not in labels:
                handles.append(h)
                labels.append("sync instant t*")
        else:
            h = ax.scatter(xs, ys, marker="|", s=40, color="white", linewidths=1.5, zorder=4)
            if "b formed t_b" not in labels:
                handles.append(plt.Line2D([], [], marker="|", ls="", color="0.2", markersize=8))
                labels.append("b formed t_b")
    ax.legend(handles, labels, fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)


class _Only:
    """A beliefs view whose ``b`` is the field ``name`` and which has nothing else, so that
    belief_classes reads exactly that one field (b or s) the way it reads b."""

    def __init__(self, beliefs, name: str):
        self._b, self._name = beliefs, name

    def __contains__(self, name: str) -> bool:
        return name == "b" and self._name in self._b

    def __getitem__(self, name: str) -> np.ndarray:
        return self._b[self._name]


def _probability_panel(ax, run: RunDir, beliefs) -> None:
    t = beliefs.time_s
    behavior = run.segments[0].get("behavior")
    if "P" in beliefs and beliefs["P"].ndim == 3 and behavior in CLASSES and len(t) and beliefs["P"].shape[-1] == len(CLASSES):
        k = CLASSES.index(behavior)
        for j in range(beliefs["P"].shape[1]):
            ax.plot(t, beliefs["P"][:, j, k], lw=0.8, alpha=0.7, color=BEHAVIOR_COLORS[behavior])
        ax.set_ylim(-0.02, 1.02)
        ax.set_ylabel(f"P({behavior})\none line per robot", fontsize=8)
        return
    anomaly = beliefs.fields.get("anomaly")
    if anomaly is not None and anomaly.dtype.kind == "f" and anomaly.ndim == 2:
        for j in range(anomaly.shape[1]):
            ax.plot(t, anomaly[:, j], lw=0.8, alpha=0.7, color="0.3")
        ax.set_ylabel("anomaly", fontsize=8)


def _fault_decor(ax, faults: list[dict], label: bool) -> None:
    """Shade every fault window; on the top panel, name each one above it."""
    for f in faults:
        ax.axvspan(f["start_s"], f["end_s"], color=FAULT_COLORS.get(f["kind"], "0.5"), alpha=0.16 if f["kind"] != "crash" else 0.1, lw=0)
    if label:
        for i, f in enumerate(faults):
            ax.text(f["start_s"], 1.0 - 0.13 * (i % 4), " " + f["label"], transform=ax.get_xaxis_transform(), fontsize=7,
                    va="top", ha="left", color=FAULT_COLORS.get(f["kind"], "0.3"), clip_on=True)


#: Panels of ``plot_run``, top to bottom; ``metrics`` stands for the five metric panels.
PANELS = (*METRIC_NAMES, "rates", "latency", "b", "s", "P")


def parse_panels(spec: str | list[str] | None) -> list[str] | None:
    """``"metrics,b,s"`` -> the panel names in PANELS order (UserError names an unknown one)."""
    if spec is None:
        return None
    names = [p.strip() for p in (spec.split(",") if isinstance(spec, str) else spec) if p.strip()]
    out: list[str] = []
    for name in names:
        expanded = list(METRIC_NAMES) if name == "metrics" else [name]
        for e in expanded:
            if e not in PANELS:
                raise UserError(f"--panels: unknown panel {name!r}; choose from metrics, {', '.join(PANELS)}")
            if e not in out:
                out.append(e)
    if not out:
        raise UserError("--panels: name at least one panel")
    return sorted(out, key=PANELS.index)


def plot_run(run: RunDir | str | Path, bands: Bands | None = None, panels: list[str] | str | None = None):
    """The run's time-series figure (a matplotlib Figure; saving it is the caller's job): the swarm metrics
    with their bands, message rates and latency, each robot's b and s with sync instants and Δ, and P.
    Fault windows are shaded and labelled on every panel. ``panels``: which (see PANELS; default: every
    one the run has data for)."""
    from .faults import fault_windows

    run = run if isinstance(run, RunDir) else RunDir(run)
    bands = bands if bands is not None else run_bands(run)
    available = [*METRIC_NAMES]
    if run.messages is not None:
        available += ["rates", "latency"]
    if run.beliefs is not None:
        available += ["b", "s", "P"]
    wanted = parse_panels(panels) or available
    missing = [p for p in wanted if p not in available]
    if missing:
        raise UserError(f"--panels: this run has no data for {', '.join(missing)} (no messages.csv / beliefs.csv)",
                        source=str(run.path))
    m = run.metrics
    t = m["time_s"]
    converged = m.get("converged")
    faults = fault_windows(run)
    sync = run.summary.sync_segments()
    beliefs = _Filled(run.beliefs) if any(p in wanted for p in ("b", "s", "P")) else None
    heights = [1.6 if p in ("b", "s") else 1.0 for p in wanted]
    fig, axes = plt.subplots(len(wanted), 1, sharex=True, figsize=(10, 1.45 * sum(heights) + 1.1), squeeze=False,
                             gridspec_kw={"height_ratios": heights})
    axes = list(axes[:, 0])
    rasters = []
    for name, ax in zip(wanted, axes):
        if name in METRIC_NAMES:
            ax.plot(t, m[name], lw=1.1, color="0.15")
            ax.set_ylabel(METRIC_LABELS[name], fontsize=8)
            ax.margins(x=0)
            _band_decor(ax, run, bands, name)
        elif name == "rates":
            _rate_panel(ax, run)
        elif name == "latency":
            _latency_panel(ax, run)
        elif name in ("b", "s"):
            _belief_lane(ax, run, beliefs, name, sync)
            rasters.append(ax)
        elif name == "P":
            _probability_panel(ax, run, beliefs)
    for i, ax in enumerate(axes):
        if ax not in rasters:
            _shade_converged(ax, t, converged)
        _fault_decor(ax, faults, label=i == 0)
        _segments_decor(ax, run, label=i == 0)
        ax.tick_params(labelsize=8)
        ax.grid(alpha=0.25, lw=0.5)
    axes[-1].set_xlabel("time (s)")
    axes[-1].set_xlim(0, max(run.duration_s, float(t[-1]) if len(t) else 0.0) or 1.0)
    handles = [plt.Line2D([], [], color="k", lw=1.2), plt.Rectangle((0, 0), 1, 1, color=CONVERGED_COLOR, alpha=0.3)]
    labels = ["t_GT", "converged"]
    if bands is not None and any(p in METRIC_NAMES for p in wanted):
        handles.append(plt.Rectangle((0, 0), 1, 1, color="0.5", alpha=0.15))
        labels.append("behavior's band (tint: its colour)")
    if len(run.segments) > 1:
        handles.append(plt.Line2D([], [], color="0.3", ls="--", lw=0.8))
        labels.append("schedule switch")
    for kind in dict.fromkeys(f["kind"] for f in faults):
        handles.append(plt.Rectangle((0, 0), 1, 1, color=FAULT_COLORS[kind], alpha=0.3))
        labels.append(FAULT_NAMES[kind])
    fig.legend(handles, labels, loc="upper right", ncol=min(4, len(labels)), fontsize=7, frameon=False, bbox_to_anchor=(0.99, 0.995))
    s = run.summary
    fig.suptitle(f"{s.name or run.name}: {'?' if s.robots is None else s.robots} robots, seed {'?' if s.seed is None else s.seed}",
                 fontsize=10, x=0.01, y=0.995, ha="left", va="top")
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.45 / fig.get_figheight()))
    return fig


#: Figure formats ``save_figure`` writes, by file suffix.
FORMATS = (".png", ".svg", ".pdf")


def save_figure(fig, out: str | Path, dpi: int = 110) -> Path:
    """Write ``fig`` to ``out`` (PNG, SVG or PDF by suffix), close it, return the path."""
    out = Path(out)
    if out.suffix.lower() not in FORMATS:
        plt.close(fig)
        raise UserError(f"unknown figure format {out.suffix or '(none)'!r}; use one of {', '.join(FORMATS)}", source=str(out))
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out, dpi=dpi)
    finally:
        plt.close(fig)
    return out
