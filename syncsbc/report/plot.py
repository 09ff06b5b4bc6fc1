"""A run's time series as one PNG: the five swarm metrics with their convergence bands, the converged
stretches shaded and t_GT marked per segment; below them, when the run has them, message rate and
delivery latency (messages.csv) and each robot's belief over time (beliefs.csv)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402

from ..core.classes import CLASSES  # noqa: E402
from ..errors import UserError  # noqa: E402
from ..measure.bands import Bands, load_bands  # noqa: E402
from ..measure.metrics import METRIC_NAMES  # noqa: E402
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


def _message_panels(axes, run: RunDir) -> None:
    msgs = run.messages
    ax_rate, ax_lat = axes
    t = msgs["time_s"]
    dur = max(run.duration_s, float(t.max()) if len(t) else 0.0, 1e-9)
    edges = np.arange(0.0, dur + 1.0, 1.0)
    events = msgs["event"].astype(str)
    for ev in sorted(set(events.tolist())):
        counts, _ = np.histogram(t[events == ev], bins=edges)
        ax_rate.stairs(counts, edges, lw=1, label=str(ev))
    ax_rate.set_ylabel("messages / s", fontsize=8)
    if len(t):
        ax_rate.legend(fontsize=7, loc="upper right", ncol=4)
    lat = msgs.get("latency_s")
    if lat is not None and lat.dtype.kind == "f" and np.isfinite(lat).any():
        ok = np.isfinite(lat)
        ms = lat[ok] * 1e3
        ax_lat.plot(t[ok], ms, ".", ms=2, alpha=0.5, color="0.3")
        if np.ptp(ms) < 1e-3:  # a constant latency (up to float rounding): centre it in a 2 ms window
            ax_lat.set_ylim(ms.mean() - 1.0, ms.mean() + 1.0)
        ax_lat.ticklabel_format(axis="y", useOffset=False)
    else:
        ax_lat.text(0.5, 0.5, "no delivery latencies", transform=ax_lat.transAxes, ha="center", va="center")
    ax_lat.set_ylabel("latency (ms)", fontsize=8)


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


def _belief_panels(axes, run: RunDir) -> None:
    beliefs = _Filled(run.beliefs)
    ax_b, ax_p = axes
    classes = belief_classes(beliefs)
    t = beliefs.time_s
    if classes is not None and len(t):
        cmap = ListedColormap([NO_BELIEF_COLOR, *(BEHAVIOR_COLORS[b] for b in CLASSES)])
        t_edges = np.append(t, max(run.duration_s, t[-1]))  # each row holds until the next
        r_edges = np.arange(len(beliefs.robots) + 1) - 0.5
        ax_b.pcolormesh(t_edges, r_edges, classes.T + 1, cmap=cmap, vmin=-0.5, vmax=len(CLASSES) + 0.5,
                        shading="flat")
        ax_b.set_ylim(r_edges[-1], r_edges[0])
        handles = [plt.Rectangle((0, 0), 1, 1, color=BEHAVIOR_COLORS[b]) for b in CLASSES]
        ax_b.legend(handles, CLASSES, fontsize=7, loc="upper right", ncol=3)
    ax_b.set_ylabel("belief per robot", fontsize=8)
    behavior = run.segments[0].get("behavior")
    if "P" in beliefs and beliefs["P"].ndim == 3 and behavior in CLASSES and len(t):
        k = CLASSES.index(behavior) if beliefs["P"].shape[-1] == len(CLASSES) else None
        if k is not None:
            for j in range(beliefs["P"].shape[1]):
                ax_p.plot(t, beliefs["P"][:, j, k], lw=0.8, alpha=0.7)
            ax_p.set_ylim(-0.02, 1.02)
            ax_p.set_ylabel(f"P({behavior})", fontsize=8)
            return
    anomaly = beliefs.fields.get("anomaly")
    if anomaly is not None and anomaly.dtype.kind == "f" and anomaly.ndim == 2:
        for j in range(anomaly.shape[1]):
            ax_p.plot(t, anomaly[:, j], lw=0.8, alpha=0.7)
        ax_p.set_ylabel("anomaly", fontsize=8)
    else:
        ax_p.set_visible(False)


def plot_run(run: RunDir | str | Path, out: str | Path | None = None, bands: Bands | None = None) -> Path:
    """Write the run's time-series figure as PNG (default RUN_DIR/metrics.png) and return its path."""
    run = run if isinstance(run, RunDir) else RunDir(run)
    out = Path(out) if out is not None else run.path / "metrics.png"
    bands = bands if bands is not None else run_bands(run)
    m = run.metrics
    t = m["time_s"]
    converged = m.get("converged")
    extra = (2 if run.messages is not None else 0) + (2 if run.beliefs is not None else 0)
    rows = len(METRIC_NAMES) + extra
    fig, axes = plt.subplots(rows, 1, sharex=True, figsize=(9, 1.55 * rows + 0.8), squeeze=False)
    axes = axes[:, 0]
    try:
        for i, name in enumerate(METRIC_NAMES):
            ax = axes[i]
            ax.plot(t, m[name], lw=1.1, color="0.15")
            ax.set_ylabel(METRIC_LABELS[name], fontsize=8)
            ax.margins(x=0)
            _band_decor(ax, run, bands, name)
        k = len(METRIC_NAMES)
        if run.messages is not None:
            _message_panels(axes[k : k + 2], run)
            k += 2
        if run.beliefs is not None:
            _belief_panels(axes[k : k + 2], run)
        raster = axes[k] if run.beliefs is not None else None
        for i, ax in enumerate(axes):
            if ax is not raster:
                _shade_converged(ax, t, converged)
            _segments_decor(ax, run, label=i == 0)
            ax.tick_params(labelsize=8)
            ax.grid(alpha=0.25, lw=0.5)
        axes[-1].set_xlabel("time (s)")
        axes[-1].set_xlim(0, max(run.duration_s, float(t[-1]) if len(t) else 0.0) or 1.0)
        title = (f"{run.name}: {run.summary.get('robots', '?')} robots, seed {run.summary.get('seed', '?')}"
                 "   (black line: t_GT; gold: converged; tint: the behavior's band)")
        fig.suptitle(title, fontsize=10, x=0.01, ha="left")
        fig.tight_layout(rect=(0, 0, 1, 0.99))
        out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out, dpi=110)
    finally:
        plt.close(fig)
    return out
