"""Per-robot sliding windows of ToF samples, classified in one batch per moment (numpy only, no torch).

How the kernel uses it::

    wc = WindowClassifier(load_classifier("builtin"), n_robots=8)    # window/stride from the checkpoint
    # every time robot i's ToF sensor produces a sample (metres):
    wc.push(i, tof_m, time_s)                # True when robot i's window fell due with this sample
    # or, for a batch of reads (the kernel's tof_listeners signature): wc.push_many(robots, tof_m, times_s)
    # after all events of the current simulated moment have been processed:
    preds = wc.flush()                       # Predictions(robots, probs): one batched forward pass
    for robot, p, t in zip(*preds): ...      # p: (n_classes,) probabilities in CLASSES order; t: window end, s

A robot's first window is due at its ``window``-th sample, then every ``stride`` samples. What a due
window needs is captured when it falls due (here: a copy of the window), so later samples never change
it; ``flush`` classifies everything pending in one batch and returns results in push order. Batched and
one-at-a-time results agree to 1e-5. :class:`~.streaming.StreamingClassifier` is the same interface with
the TCN's per-layer activations kept over the stream.
"""

from __future__ import annotations

from typing import Any, NamedTuple, Protocol

import numpy as np


_NONE = np.zeros(0, dtype=np.int64)
_NONE.setflags(write=False)


class WindowModel(Protocol):
    """Anything that turns windows into class probabilities (a :class:`~.inference.Classifier` or the oracle)."""

    classes: tuple[str, ...]

    def predict_proba(self, windows_m: np.ndarray, truth: np.ndarray | None = None) -> np.ndarray:
        """``(B, T)`` ToF windows in metres (and each window's true class or -1) -> ``(B, M)`` float32."""


class Predictions(NamedTuple):
    """One flush, in push order: ``robots`` (k,) int64, ``probs`` (k, n_classes) float32 in CLASSES order,
    ``times_s`` (k,) float64 time of each window's last sample (NaN when pushed without a time)."""

    robots: np.ndarray
    probs: np.ndarray
    times_s: np.ndarray


class WindowClassifier:
    """Per-robot sliding windows of ``window`` samples advanced by ``stride``, classified in batches."""

    #: How the windows are classified ('windowed': each due window through the whole model).
    inference = "windowed"

    def __init__(self, model: WindowModel, n_robots: int, *, window: int | None = None, stride: int | None = None):
        self.model = model
        self.n_robots = int(n_robots)
        self.window = int(window if window is not None else model.window)
        self.stride = int(stride if stride is not None else model.stride)
        if self.n_robots < 1 or self.window < 1 or self.stride < 1:
            raise ValueError("n_robots, window and stride must be at least 1")
        self._buf = np.zeros((self.n_robots, self.window), dtype=np.float32)
        self._count = np.zeros(self.n_robots, dtype=np.int64)
        self._order = np.arange(self.window, dtype=np.int64)
        self._due_robots: list[np.ndarray] = []
        self._due_items: list[Any] = []
        self._due_truth: list[np.ndarray] = []
        self._due_times: list[np.ndarray] = []

    @property
    def pending(self) -> int:
        """Windows due and not yet classified."""
        return int(sum(len(r) for r in self._due_robots))

    def samples_seen(self, robot: int) -> int:
        """Samples pushed for ``robot`` since the start (or its last reset)."""
        return int(self._count[robot])

    def push(self, robot: int, sample_m: float, time_s: float = np.nan, truth: int = -1) -> bool:
        """Add one ToF sample (metres, taken at ``time_s``) for ``robot``; True when its window fell due.

        ``truth`` is the robot's true class index (-1 unknown); only the oracle model reads it.
        """
        return bool(self.push_many([robot], [sample_m], [time_s], [truth]).size)

    def push_many(self, robots, samples_m, times_s=None, truth=None) -> np.ndarray:
        """Add samples in order, ``samples_m[j]`` (metres, at ``times_s[j]``) to robot ``robots[j]``.

        Returns the ids whose window fell due. A robot may appear more than once (its samples are taken in
        order); ``truth`` as in :meth:`push`. This matches the kernel's ``tof_listeners(robots, times_s, tof_m)``.
        """
        r = np.asarray(robots, dtype=np.int64).reshape(-1)
        x = np.asarray(samples_m, dtype=np.float32).reshape(-1)
        n = len(r)
        if not (len(x) == n and (times_s is None or np.size(times_s) == n) and (truth is None or np.size(truth) == n)):
            raise ValueError("one sample, time and truth per robot id")
        if n == 0:
            return _NONE
        increasing = n == 1 or bool((r[1:] > r[:-1]).all())  # the kernel's batches: distinct, in id order
        lo, hi = (r[0], r[-1]) if increasing else (r.min(), r.max())
        if lo < 0 or hi >= self.n_robots:
            raise IndexError(f"robot ids must be in [0, {self.n_robots})")
        if increasing or len(np.unique(r)) == n:
            return self._push_distinct(r, x, times_s, truth)
        ts = np.full(n, np.nan) if times_s is None else np.asarray(times_s, dtype=np.float64).reshape(-1)
        t = np.full(n, -1, dtype=np.int64) if truth is None else np.asarray(truth, dtype=np.int64).reshape(-1)
        due = [self._push_distinct(r[j:j + 1], x[j:j + 1], ts[j:j + 1], t[j:j + 1]) for j in range(n)]
        return np.concatenate(due)

    def _push_distinct(self, r: np.ndarray, x: np.ndarray, times_s, truth) -> np.ndarray:
        c = self._count[r]
        self._buf[r, c % self.window] = x
        c += 1
        self._count[r] = c
        due = c >= self.window
        if not due.any():
            return _NONE
        due &= (c - self.window) % self.stride == 0
        if not due.any():
            return _NONE
        dr = r[due]
        self._due_robots.append(dr)
        self._due_items.append(self._capture(dr))
        k = len(dr)
        self._due_truth.append(np.full(k, -1, np.int64) if truth is None
                               else np.asarray(truth, dtype=np.int64).reshape(-1)[due])
        self._due_times.append(np.full(k, np.nan) if times_s is None
                               else np.asarray(times_s, dtype=np.float64).reshape(-1)[due])
        return dr

    def _window_samples(self, robots: np.ndarray, first: int, n: int) -> np.ndarray:
        """``(k, n)`` float32: samples ``first .. first + n - 1`` (0 = oldest) of each robot's current window."""
        idx = (self._count[robots, None] + first + self._order[None, :n]) % self.window
        return self._buf[robots[:, None], idx]

    def _capture(self, robots: np.ndarray) -> Any:
        """What classifying the windows just due for (distinct) ``robots`` needs: here, a copy of each."""
        return self._window_samples(robots, 0, self.window)

    def _classify(self, items: list[Any], truth: np.ndarray) -> np.ndarray:
        """``(k, n_classes)`` probabilities for the captured ``items`` (in push order)."""
        return self.model.predict_proba(np.concatenate(items), truth)

    def flush(self) -> Predictions:
        """Classify every pending window in one batch and clear the queue."""
        if not self._due_robots:
            m = len(self.model.classes)
            return Predictions(np.zeros(0, np.int64), np.zeros((0, m), np.float32), np.zeros(0))
        robots = np.concatenate(self._due_robots)
        truth = np.concatenate(self._due_truth)
        times = np.concatenate(self._due_times)
        items = self._due_items
        self._due_robots, self._due_items, self._due_truth, self._due_times = [], [], [], []
        return Predictions(robots, self._classify(items, truth), times)

    def reset(self, robots: np.ndarray | None = None) -> None:
        """Forget the history of ``robots`` (all when None), e.g. after a robot restarts."""
        sel = slice(None) if robots is None else np.asarray(robots, dtype=np.int64)
        self._count[sel] = 0
        self._buf[sel] = 0.0
