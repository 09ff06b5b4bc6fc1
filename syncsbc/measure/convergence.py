"""Ground-truth convergence: t_GT is when the swarm metrics enter a behavior's bands and then stay there.

Rule (the same streaming and offline): feed samples in time order; a sample is *inside* when every banded
metric lies in its band. A run of consecutive inside samples starting at time t_a establishes
convergence at the first inside sample t_k with t_k - t_a >= hold_s, and then t_GT = t_a. Once
established t_GT is final; any outside sample before that restarts the wait. With hold_s = 0 the first
inside sample establishes it. A run still shorter than hold_s when the data end gives no t_GT (None).
Times are seconds.
"""

from __future__ import annotations

from typing import Iterable, Mapping

import numpy as np

from .bands import Bands, BehaviorBands

#: Slack on the hold comparison, seconds, so that sample times like 0.1 * k reach whole hold times.
TIME_EPS_S = 1e-9


def _behavior_bands(bands: Bands, behavior: str, hold_s: float | None) -> tuple[BehaviorBands, float]:
    bb = bands[behavior]
    hold = bb.hold_s if hold_s is None else float(hold_s)
    if not hold >= 0:
        raise ValueError(f"hold_s must be >= 0, got {hold_s}")
    return bb, hold


class ConvergenceDetector:
    """Streaming detector for one behavior: call ``update`` with each metric sample in time order."""

    def __init__(self, bands: Bands, behavior: str, hold_s: float | None = None):
        self.behavior = behavior
        self._bands, self.hold_s = _behavior_bands(bands, behavior, hold_s)
        self._entered_s: float | None = None
        self._t_gt_s: float | None = None
        self._last_s = -np.inf

    @property
    def t_gt_s(self) -> float | None:
        """Time the metrics entered the bands for good, seconds; None until established."""
        return self._t_gt_s

    @property
    def inside_since_s(self) -> float | None:
        """Start of the current run of in-band samples, seconds (None when the last sample was outside)."""
        return self._entered_s

    def update(self, t_s: float, values: Mapping[str, float]) -> bool:
        """Feed one sample at time t_s (seconds, non-decreasing); return whether convergence is established."""
        if self._t_gt_s is not None:
            return True
        if t_s < self._last_s:
            raise ValueError(f"samples must come in time order: {t_s} s after {self._last_s} s")
        self._last_s = t_s
        if not self._bands.inside(values):
            self._entered_s = None
            return False
        if self._entered_s is None:
            self._entered_s = float(t_s)
        if t_s - self._entered_s >= self.hold_s - TIME_EPS_S:
            self._t_gt_s = self._entered_s
            return True
        return False


def inside_mask(metrics: Mapping[str, np.ndarray], bands: Bands, behavior: str) -> np.ndarray:
    """Boolean mask of the samples whose banded metrics are all in the behavior's bands."""
    bb = bands[behavior]
    mask = bb.inside({k: np.asarray(metrics[k], dtype=float) for k in bb.bands})
    return np.asarray(mask, dtype=bool)


def first_hold(time_s: np.ndarray, inside: np.ndarray, hold_s: float) -> float | None:
    """Start time of the first run of consecutive True samples lasting >= hold_s seconds, else None."""
    t = np.asarray(time_s, dtype=float)
    ok = np.asarray(inside, dtype=bool)
    if t.shape != ok.shape or t.ndim != 1:
        raise ValueError(f"time and mask must be equal-length 1-D arrays, got {t.shape} and {ok.shape}")
    if not ok.any():
        return None
    edges = np.diff(np.concatenate(([0], ok.astype(np.int8), [0])))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1  # last index of each run
    held = t[ends] - t[starts] >= hold_s - TIME_EPS_S
    if not held.any():
        return None
    return float(t[starts[np.argmax(held)]])


def detect_convergence(
    time_s: np.ndarray,
    metrics: Mapping[str, np.ndarray],
    bands: Bands,
    behavior: str,
    hold_s: float | None = None,
) -> float | None:
    """Offline t_GT in seconds (None if never established) for samples at time_s; equals the streaming answer."""
    _, hold = _behavior_bands(bands, behavior, hold_s)
    t = np.asarray(time_s, dtype=float)
    if np.any(np.diff(t) < 0):
        raise ValueError("time_s must be non-decreasing")
    return first_hold(t, inside_mask(metrics, bands, behavior), hold)


def converged_mask(time_s: np.ndarray, t_gt_s: float | None, end_s: float | None = None) -> np.ndarray:
    """The ``converged`` column (int8): 1 where t_gt_s <= time < end_s (end_s None: to the end), else 0."""
    t = np.asarray(time_s, dtype=float)
    if t_gt_s is None:
        return np.zeros(t.shape, dtype=np.int8)
    on = t >= t_gt_s
    if end_s is not None:
        on &= t < end_s
    return on.astype(np.int8)


def segment_convergence(
    time_s: np.ndarray,
    metrics: Mapping[str, np.ndarray],
    bands: Bands,
    segments: Iterable[Mapping],
    hold_s: float | None = None,
) -> list[float | None]:
    """t_GT per segment ({behavior, start_s, end_s}), using only samples with start_s <= t < end_s.

    Segments whose behavior is None or has no bands get None. The last segment includes its end time.
    """
    t = np.asarray(time_s, dtype=float)
    segs = list(segments)
    out: list[float | None] = []
    for i, seg in enumerate(segs):
        behavior = seg.get("behavior")
        if behavior is None or behavior not in bands:
            out.append(None)
            continue
        start = float(seg.get("start_s", 0.0))
        end = seg.get("end_s")
        last = i == len(segs) - 1
        sel = t >= start
        if end is not None:
            sel &= (t <= end) if last else (t < end)
        out.append(detect_convergence(t[sel], {k: np.asarray(v)[sel] for k, v in metrics.items()}, bands, behavior, hold_s))
    return out


def segments_converged_mask(time_s: np.ndarray, segments: Iterable[Mapping]) -> np.ndarray:
    """The ``converged`` column over several segments ({start_s, end_s, t_gt_s}): 1 from each t_GT to its end."""
    t = np.asarray(time_s, dtype=float)
    segs = list(segments)
    out = np.zeros(t.shape, dtype=np.int8)
    for i, seg in enumerate(segs):
        end = None if i == len(segs) - 1 else seg.get("end_s")
        out |= converged_mask(t, seg.get("t_gt_s"), end)
    return out
