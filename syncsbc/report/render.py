"""An animated GIF of a run from robots.csv: the arena, each robot as a circle filled with the colour of its
internal belief b and ringed with that of its synchronized belief s (beliefs.csv; grey: none), a heading
line, its ToF ray (length tof_m from the sensor on the body edge; red while it detects a robot; none before
its first reading), crashed robots faded and crossed, the behavior label and time, a colour legend, and,
when messages.csv exists, a faint line for each message delivered since the last frame."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection, LineCollection  # noqa: E402
from PIL import Image  # noqa: E402

from ..errors import UserError  # noqa: E402
from ..core.classes import CLASSES  # noqa: E402
from .faults import fault_windows  # noqa: E402
from .plot import BEHAVIOR_COLORS, NO_BELIEF_COLOR, _Filled, _Only, belief_classes  # noqa: E402
from .rundir import RunDir  # noqa: E402
from .sensing import first_tof_times  # noqa: E402

#: Journal events that mean "a receiver got this message".
DELIVERY_EVENTS = frozenset({"deliver", "delivered", "receive", "received", "recv", "rx"})
RAY_DETECTED = "#e41a1c"
RAY_CLEAR = "#9e9e9e"
LABEL_MAX_ROBOTS = 16


def frame_indices(n_samples: int, every: int, max_frames: int) -> np.ndarray:
    """Sample indices to draw: every ``every``-th, thinned further so there are at most ``max_frames``."""
    if every < 1 or max_frames < 1:
        raise UserError("--every and --max-frames must be at least 1")
    if n_samples == 0:
        return np.zeros(0, dtype=int)
    stride = max(every, math.ceil(n_samples / max_frames))
    return np.arange(0, n_samples, stride)[:max_frames]


def _message_links(run: RunDir) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(time_s, sender, receiver) of deliveries (rows with a receiver when no event says 'delivered')."""
    msgs = run.messages
    if msgs is None or "sender" not in msgs or "receiver" not in msgs:
        return None
    snd, rcv = msgs["sender"], msgs["receiver"]
    if snd.dtype.kind != "f" or rcv.dtype.kind != "f":
        return None
    ok = np.isfinite(snd) & np.isfinite(rcv)
    if "event" in msgs:
        delivered = np.isin(np.char.lower(msgs["event"].astype(str)), list(DELIVERY_EVENTS))
        if delivered.any():
            ok &= delivered
    return msgs["time_s"][ok], snd[ok].astype(int), rcv[ok].astype(int)


def _belief_classes(run: RunDir, robots: np.ndarray):
    """(belief times, b classes (T, N), s classes (T, N)) on the beliefs' own time grid, held between rows,
    columns in the order of ``robots`` (-1: no belief, or no row for that robot); Nones without beliefs.csv."""
    if run.beliefs is None:
        return None, None, None
    filled = _Filled(run.beliefs)
    col = {int(r): j for j, r in enumerate(filled.robots)}
    out = []
    for field in ("b", "s"):
        cls = belief_classes(_Only(filled, field)) if field in filled else None
        grid = np.full((len(filled.time_s), len(robots)), -1, dtype=int)
        if cls is not None:
            for j, r in enumerate(robots):
                if int(r) in col:
                    grid[:, j] = cls[:, col[int(r)]]
        out.append(grid)
    return filled.time_s, out[0], out[1]


class _Scene:
    """The figure and its artists, updated in place frame after frame."""

    def __init__(self, run: RunDir, dpi: int):
        self.run = run
        w, h = run.arena_m
        self.radius = run.robot_radius_m
        track = run.robots
        self.track = track
        n = len(track.robots)
        inch = 5.0 / max(w, h)
        legend_in = 0.75  # below the arena: the colour legend
        self.fig = plt.figure(figsize=(w * inch + 0.2, h * inch + 0.55 + legend_in), dpi=dpi)
        total = h * inch + 0.55 + legend_in
        self.ax = self.fig.add_axes((0.02, legend_in / total, 0.96, 0.96 * (h * inch) / total))
        ax = self.ax
        ax.set_xlim(-0.02 * w, 1.02 * w)
        ax.set_ylim(-0.02 * h, 1.02 * h)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        for side in ax.spines.values():
            side.set_visible(False)
        arena = ax.add_patch(plt.Rectangle((0, 0), w, h, fill=False, lw=2, color="0.2"))
        self.links = LineCollection([], colors="#7b3294", linewidths=1.0, linestyles=":", alpha=0.8, zorder=1)
        self.rays = LineCollection([], linewidths=1.4, zorder=2)
        d = np.full(n, 2 * self.radius)
        self.bodies = EllipseCollection(d, d, np.zeros(n), units="xy", offsets=np.zeros((n, 2)),
                                        offset_transform=ax.transData, facecolors="#cfe3f5", edgecolors="0.15",
                                        linewidths=1.0, zorder=3)
        self.headings = LineCollection([], colors="0.1", linewidths=1.4, zorder=4)
        self.crossed = LineCollection([], colors="k", linewidths=1.6, zorder=6)
        for artist in (self.links, self.rays, self.bodies, self.headings, self.crossed):
            ax.add_collection(artist)
        self.rays.set_clip_path(arena)
        self.ids = []
        if n <= LABEL_MAX_ROBOTS:
            self.ids = [ax.text(0, 0, str(r), fontsize=7, ha="left", va="top", color="0.25", zorder=5) for r in track.robots]
        self.title = self.fig.text(0.03, 0.985, "", fontsize=10, va="top", ha="left")
        self.clock = self.fig.text(0.97, 0.985, "", fontsize=10, va="top", ha="right", family="monospace")
        self.robot_row = {int(r): j for j, r in enumerate(track.robots)}
        self.first_read = first_tof_times(run, track.robots)
        self.crashes = [f for f in fault_windows(run) if f["kind"] == "crash"]
        self.belief_t, self.b_class, self.s_class = _belief_classes(run, track.robots)
        self._legend()
        self.converged = None
        if run.has("metrics.csv"):
            m = run.metrics
            if "converged" in m:
                self.converged = (m["time_s"], m["converged"])

    def draw(self, k: int, link_rows: np.ndarray | None, senders=None, receivers=None) -> np.ndarray:
        """Update the artists to sample k; return the frame as an (H, W, 3) uint8 array."""
        tr = self.track
        t = float(tr.time_s[k])
        x, y, th = tr["x_m"][k], tr["y_m"][k], tr["theta_rad"][k]
        tof = tr["tof_m"][k] if "tof_m" in tr else np.full(x.shape, np.nan)
        det = tr["detected"][k] > 0.5 if "detected" in tr else np.zeros(x.shape, bool)
        c, s = np.cos(th), np.sin(th)
        pos = np.c_[x, y]
        edge = pos + self.radius * np.c_[c, s]
        self.bodies.set_offsets(pos)
        b, sc = self._classes_at(t)
        down = np.array([any(int(r) in f["robots"] and f["start_s"] <= t < f["end_s"] for f in self.crashes)
                         for r in tr.robots], dtype=bool)
        face = [NO_BELIEF_COLOR if k < 0 else BEHAVIOR_COLORS[CLASSES[k]] for k in b]
        self.bodies.set_facecolors([(*matplotlib.colors.to_rgb(c), 0.35 if d else 1.0) for c, d in zip(face, down)])
        self.bodies.set_edgecolors(["0.15" if k < 0 else BEHAVIOR_COLORS[CLASSES[k]] for k in sc])
        self.bodies.set_linewidths(np.where(sc >= 0, 2.6, 1.0))
        cross = []
        for j in np.flatnonzero(down):
            q = 0.8 * self.radius
            cross += [[(x[j] - q, y[j] - q), (x[j] + q, y[j] + q)], [(x[j] - q, y[j] + q), (x[j] + q, y[j] - q)]]
        self.crossed.set_segments(cross)
        self.headings.set_segments(np.stack([pos, edge], axis=1))
        length = np.where(np.isfinite(tof) & (t >= self.first_read), tof, 0.0)  # no placeholder before a reading
        self.rays.set_segments(np.stack([edge, edge + length[:, None] * np.c_[c, s]], axis=1))
        self.rays.set_colors([RAY_DETECTED if d else RAY_CLEAR for d in det])
        self.rays.set_linewidths(np.where(det, 2.2, 1.0))
        for j, label in enumerate(self.ids):
            label.set_position((x[j] + 0.75 * self.radius, y[j] - 0.75 * self.radius))
        segs = []
        if link_rows is not None and len(link_rows):
            for snd, rcv in zip(senders[link_rows], receivers[link_rows]):
                a, b = self.robot_row.get(int(snd)), self.robot_row.get(int(rcv))
                if a is not None and b is not None:
                    segs.append([pos[a], pos[b]])
        self.links.set_segments(segs)
        seg = self.run.segment_at(t)
        behavior = seg.get("behavior")
        ctrl = seg.get("controller")
        text = (behavior or "no behavior").replace("_", " ") + (f" ({ctrl})" if ctrl else "")
        if self.converged is not None:
            ct, cv = self.converged
            i = int(np.searchsorted(ct, t, side="right")) - 1
            if i >= 0 and cv[i] > 0.5:
                text += "  converged"
        self.title.set_text(text)
        self.title.set_color(BEHAVIOR_COLORS.get(behavior, "0.1"))
        self.clock.set_text(f"t = {t:6.1f} s")
        self.fig.canvas.draw()
        return np.asarray(self.fig.canvas.buffer_rgba())[..., :3].copy()

    def _classes_at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Each robot's b and s class index at time t (-1: none)."""
        n = len(self.track.robots)
        if self.belief_t is None or not len(self.belief_t):
            return np.full(n, -1), np.full(n, -1)
        i = int(np.searchsorted(self.belief_t, t, side="right")) - 1
        if i < 0:
            return np.full(n, -1), np.full(n, -1)
        return self.b_class[i], self.s_class[i]

    def _legend(self) -> None:
        from matplotlib.lines import Line2D
        from matplotlib.patches import Patch

        handles = [Patch(facecolor=BEHAVIOR_COLORS[c], edgecolor="0.15", label=c.replace("_", " ")) for c in CLASSES]
        handles += [Patch(facecolor=NO_BELIEF_COLOR, edgecolor="0.15", label="no belief"),
                    Line2D([], [], color=RAY_CLEAR, lw=1.2, label="ToF ray"), Line2D([], [], color=RAY_DETECTED, lw=2, label="sees a robot")]
        if self.run.has("messages.csv"):
            handles.append(Line2D([], [], color="#7b3294", ls=":", lw=1.2, label="message delivered"))
        if self.crashes:
            handles.append(Line2D([], [], color="k", marker="x", ls="", label="crashed"))
        self.fig.legend(handles=handles, loc="lower center", ncol=min(5, len(handles)), fontsize=7, frameon=False,
                        title="fill: internal belief b, ring: synchronized belief s", title_fontsize=7)

    def close(self) -> None:
        plt.close(self.fig)


#: Bounds of the animation's options: resolution (dots per inch), frame rate (Hz) and length (frames).
MIN_DPI, MAX_DPI = 10, 600
MAX_FPS = 100.0
MAX_FRAMES = 10_000


def render_gif(
    run: RunDir | str | Path,
    out: str | Path | None = None,
    *,
    fps: float = 10.0,
    every: int = 1,
    max_frames: int = 300,
    links: bool = True,
    dpi: int = 80,
    progress: bool = False,
) -> Path:
    """Write the run as an animated GIF (default RUN_DIR/run.gif) and return its path.

    Frames are robots.csv samples: every ``every``-th, thinned evenly to at most ``max_frames``; ``fps``
    frames per second of GIF. ``progress`` shows a rich progress bar on stderr.
    """
    if not MIN_DPI <= dpi <= MAX_DPI:
        raise UserError(f"must be between {MIN_DPI} and {MAX_DPI}", source="--dpi")
    if not 0 < fps <= MAX_FPS:
        raise UserError(f"must be above 0 and at most {MAX_FPS:g}", source="--fps")
    if not 1 <= every or not 1 <= max_frames <= MAX_FRAMES:
        raise UserError(f"--every must be at least 1 and --max-frames between 1 and {MAX_FRAMES}", source="render")
    run = run if isinstance(run, RunDir) else RunDir(run)
    out = Path(out) if out is not None else run.path / "run.gif"
    track = run.robots
    idx = frame_indices(len(track.time_s), every, max_frames)
    if len(idx) == 0:
        raise UserError("robots.csv has no rows to render", source=str(run.path / "robots.csv"))
    link_data = _message_links(run) if links else None
    scene = _Scene(run, dpi)
    frames: list[Image.Image] = []
    try:
        bar = _progress(progress, len(idx))
        with bar as p:
            task = p.add_task("rendering", total=len(idx)) if p is not None else None
            prev_t = -math.inf
            for k in idx:
                t = float(track.time_s[k])
                rows = None
                if link_data is not None:
                    lt = link_data[0]
                    rows = np.flatnonzero((lt > prev_t) & (lt <= t))
                prev_t = t
                arr = scene.draw(int(k), rows, *(link_data[1:] if link_data is not None else (None, None)))
                frames.append(Image.fromarray(arr).quantize(colors=64, method=Image.Quantize.MEDIANCUT))
                if p is not None:
                    p.advance(task)
    finally:
        scene.close()
    out.parent.mkdir(parents=True, exist_ok=True)
    frames[0].save(out, save_all=True, append_images=frames[1:], duration=max(20, round(1000 / fps)), loop=0,
                   optimize=False, disposal=1)
    return out


class _NoProgress:
    def __enter__(self):
        return None

    def __exit__(self, *exc):
        return False


def _progress(enabled: bool, total: int):
    if not enabled:
        return _NoProgress()
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
                    console=Console(stderr=True))
