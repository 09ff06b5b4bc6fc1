"""The oracle classifier: knows each window's true behavior and errs as configured.

It plugs into :class:`~syncsbc.learn.inference.WindowClassifier` like a trained model, so predictions come
at exactly the cadence of the learned one; draws come from one seeded Generator in push order, so a run
is reproducible and batching does not change results.
"""

from __future__ import annotations

import numpy as np

from ..core.classes import CLASSES
from ..scenario.classifier import DEFAULT_STRIDE, DEFAULT_WINDOW, OracleConfig


class OracleModel:
    """``predict_proba(windows, truth)`` from the truth only; unknown truth (-1) gives a flat Dirichlet draw."""

    def __init__(self, config: OracleConfig, rng: np.random.Generator, *, window: int = DEFAULT_WINDOW,
                 stride: int = DEFAULT_STRIDE, classes: tuple[str, ...] = CLASSES):
        self.classes = tuple(classes)
        self.window = int(window)
        self.stride = int(stride)
        self.spread = float(config.spread)
        self.rng = rng
        m = len(self.classes)
        if config.confusion is not None:
            self.confusion = np.asarray(config.confusion, dtype=np.float64)
        else:
            off = (1.0 - config.accuracy) / (m - 1)
            self.confusion = np.full((m, m), off) + np.eye(m) * (config.accuracy - off)

    def predict_proba(self, windows_m: np.ndarray, truth: np.ndarray | None = None) -> np.ndarray:
        """``(B, M)`` float32 probabilities; ``truth`` (B,) holds class indices or -1."""
        b, m = len(windows_m), len(self.classes)
        t = np.full(b, -1, np.int64) if truth is None else np.asarray(truth, np.int64)
        out = np.empty((b, m), dtype=np.float32)
        for i in range(b):
            u = self.rng.dirichlet(np.ones(m))
            if t[i] < 0:
                out[i] = u
                continue
            c = self.rng.choice(m, p=self.confusion[t[i]])
            out[i] = (1.0 - self.spread) * np.eye(m)[c] + self.spread * u
        return out
