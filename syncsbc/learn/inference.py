"""In-simulation inference: per-robot sliding windows, classified in one batch per moment.

How the kernel uses it::

    wc = WindowClassifier(load_classifier("builtin"), n_robots=8)    # window/stride from the checkpoint
    # every time robot i's ToF sensor produces a sample (metres):
    wc.push(i, tof_m, time_s)                # True when robot i's window fell due with this sample
    # or, for a batch of reads (the kernel's tof_listeners signature): wc.push_many(robots, tof_m, times_s)
    # after all events of the current simulated moment have been processed:
    preds = wc.flush()                       # Predictions(robots, probs): one batched forward pass
    for robot, p, t in zip(*preds): ...      # p: (n_classes,) probabilities in CLASSES order; t: window end, s

A robot's first window is due at its ``window``-th sample, then every ``stride`` samples. A due window is
copied when it falls due, so later samples never change it; ``flush`` classifies everything pending in
one batch (chunked at ``max_batch``) and returns results in push order. Batched and one-at-a-time
results agree to 1e-5.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple, Protocol

import numpy as np
import torch

from ..errors import UserError
from .checkpoint import Checkpoint, load_checkpoint

#: The bundled default model; ``model: builtin`` in a scenario names it.
BUILTIN_PATH = Path(__file__).parent / "weights" / "tcn-default.safetensors"


class WindowModel(Protocol):
    """Anything that turns windows into class probabilities (a :class:`Classifier` or the oracle)."""

    classes: tuple[str, ...]

    def predict_proba(self, windows_m: np.ndarray, truth: np.ndarray | None = None) -> np.ndarray:
        """``(B, T)`` ToF windows in metres (and each window's true class or -1) -> ``(B, M)`` float32."""


class Classifier:
    """A trained model ready for inference: normalises ToF windows and returns softmax probabilities."""

    def __init__(self, checkpoint: Checkpoint, max_batch: int = 64):
        self.checkpoint = checkpoint
        self.model = checkpoint.model.eval()
        self.classes = checkpoint.classes
        self.window = checkpoint.window
        self.stride = checkpoint.stride
        self.sample_rate_hz = checkpoint.sample_rate_hz
        self.max_batch = int(max_batch)
        self._mean = checkpoint.mean_m
        self._std = checkpoint.std_m

    def predict_proba(self, windows_m: np.ndarray, truth: np.ndarray | None = None) -> np.ndarray:
        """Class probabilities ``(B, M)`` float32 for ToF windows ``(B, T)`` in metres; ``truth`` is ignored."""
        x = np.asarray(windows_m, dtype=np.float32)
        if x.ndim != 2 or x.shape[1] != self.window:
            raise ValueError(f"expected windows of shape (B, {self.window}), got {x.shape}")
        out = np.empty((len(x), len(self.classes)), dtype=np.float32)
        with torch.inference_mode():
            for a in range(0, len(x), self.max_batch):
                t = (torch.from_numpy(x[a:a + self.max_batch]) - self._mean) / self._std
                out[a:a + len(t)] = torch.softmax(self.model(t), dim=1).numpy()
        return out


def load_classifier(model: str | Path = "builtin", max_batch: int = 64) -> Classifier:
    """A :class:`Classifier` from a checkpoint path, or the bundled model for ``"builtin"``."""
    if str(model) == "builtin":
        if not BUILTIN_PATH.is_file():
            raise UserError("the bundled classifier is not installed; give a model path", source="classifier.model")
        return Classifier(load_checkpoint(BUILTIN_PATH), max_batch)
    return Classifier(load_checkpoint(model), max_batch)


class Predictions(NamedTuple):
    """One flush, in push order: ``robots`` (k,) int64, ``probs`` (k, n_classes) float32 in CLASSES order,
    ``times_s`` (k,) float64 time of each window's last sample (NaN when pushed without a time)."""

    robots: np.ndarray
    probs: np.ndarray
    times_s: np.ndarray


class WindowClassifier:
    """Per-robot sliding windows of ``window`` samples advanced by ``stride``, classified in batches."""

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
        self._due_windows: list[np.ndarray] = []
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
        ts = np.full(len(r), np.nan) if times_s is None else np.asarray(times_s, dtype=np.float64).reshape(-1)
        t = np.full(len(r), -1, dtype=np.int64) if truth is None else np.asarray(truth, dtype=np.int64).reshape(-1)
        if not len(r) == len(x) == len(ts) == len(t):
            raise ValueError("one sample, time and truth per robot id")
        if len(r) and (r.min() < 0 or r.max() >= self.n_robots):
            raise IndexError(f"robot ids must be in [0, {self.n_robots})")
        if len(np.unique(r)) == len(r):
            return self._push_distinct(r, x, ts, t)
        due = [self._push_distinct(r[j:j + 1], x[j:j + 1], ts[j:j + 1], t[j:j + 1]) for j in range(len(r))]
        return np.concatenate(due)

    def _push_distinct(self, r: np.ndarray, x: np.ndarray, ts: np.ndarray, t: np.ndarray) -> np.ndarray:
        self._buf[r, self._count[r] % self.window] = x
        self._count[r] += 1
        c = self._count[r]
        due = (c >= self.window) & ((c - self.window) % self.stride == 0)
        if not due.any():
            return np.zeros(0, dtype=np.int64)
        dr = r[due]
        idx = (self._count[dr, None] + self._order[None, :]) % self.window  # oldest sample first
        self._due_robots.append(dr)
        self._due_windows.append(self._buf[dr[:, None], idx])
        self._due_truth.append(t[due])
        self._due_times.append(ts[due])
        return dr

    def flush(self) -> Predictions:
        """Classify every pending window in one batch and clear the queue."""
        if not self._due_robots:
            m = len(self.model.classes)
            return Predictions(np.zeros(0, np.int64), np.zeros((0, m), np.float32), np.zeros(0))
        robots = np.concatenate(self._due_robots)
        windows = np.concatenate(self._due_windows)
        truth = np.concatenate(self._due_truth)
        times = np.concatenate(self._due_times)
        self._due_robots, self._due_windows, self._due_truth, self._due_times = [], [], [], []
        return Predictions(robots, self.model.predict_proba(windows, truth), times)

    def reset(self, robots: np.ndarray | None = None) -> None:
        """Forget the history of ``robots`` (all when None), e.g. after a robot restarts."""
        sel = slice(None) if robots is None else np.asarray(robots, dtype=np.int64)
        self._count[sel] = 0
        self._buf[sel] = 0.0
