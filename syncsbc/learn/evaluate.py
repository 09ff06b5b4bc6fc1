"""Classifier metrics: accuracy, macro F1, Brier score, expected calibration error, confusion matrix.

- Brier score: mean over windows of ``sum_k (p_k - [y = k])^2`` (multi-class form, 0 best, 2 worst).
- ECE: :data:`ECE_BINS` = 15 equal-width bins of the top-class confidence, bin i covering
  ``(i/15, (i+1)/15]`` (the first also holds 0); ECE = ``sum_b (n_b / n) |accuracy_b - confidence_b|``.
- Macro F1: unweighted mean of per-class F1 over the classes that occur in the labels or predictions.
- Confusion matrix: rows are true classes, columns predicted, in :data:`~syncsbc.core.classes.CLASSES` order.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Iterable

import numpy as np

from ..core.classes import CLASSES
from ..errors import UserError
from .dataset import Dataset

ECE_BINS = 15


def confusion_matrix(y: np.ndarray, pred: np.ndarray, n_classes: int = len(CLASSES)) -> np.ndarray:
    """``(n_classes, n_classes)`` int64 counts, rows true, columns predicted."""
    m = np.zeros((n_classes, n_classes), dtype=np.int64)
    np.add.at(m, (np.asarray(y, np.int64), np.asarray(pred, np.int64)), 1)
    return m


def per_class_f1(cm: np.ndarray) -> np.ndarray:
    """F1 of each class from a confusion matrix; NaN for a class absent from labels and predictions."""
    tp = np.diag(cm).astype(float)
    denom = cm.sum(0) + cm.sum(1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(denom > 0, 2 * tp / denom, np.nan)


def brier_score(y: np.ndarray, probs: np.ndarray) -> float:
    """Multi-class Brier score (0 best, 2 worst)."""
    onehot = np.eye(probs.shape[1])[np.asarray(y, np.int64)]
    return float(np.mean(np.sum((probs - onehot) ** 2, axis=1)))


def expected_calibration_error(y: np.ndarray, probs: np.ndarray, bins: int = ECE_BINS) -> float:
    """ECE over ``bins`` equal-width bins of top-class confidence (see module doc)."""
    conf = probs.max(axis=1)
    correct = (probs.argmax(axis=1) == np.asarray(y)).astype(float)
    idx = np.clip(np.ceil(conf * bins).astype(np.int64) - 1, 0, bins - 1)
    total = 0.0
    for b in range(bins):
        sel = idx == b
        if sel.any():
            total += sel.mean() * abs(correct[sel].mean() - conf[sel].mean())
    return float(total)


@dataclass
class Metrics:
    """Scores of one set of windows. ``confusion`` rows are true classes (CLASSES order)."""

    windows: int
    accuracy: float
    macro_f1: float
    brier: float
    ece: float
    confusion: list[list[int]]
    f1: list[float | None]

    def as_dict(self) -> dict:
        return asdict(self)


def score(y: np.ndarray, probs: np.ndarray, bins: int = ECE_BINS) -> Metrics:
    """All metrics for labels ``y`` (n,) and probabilities ``probs`` (n, M)."""
    y = np.asarray(y, np.int64)
    probs = np.asarray(probs, np.float64)
    if len(y) == 0:
        raise ValueError("no windows to score")
    pred = probs.argmax(axis=1)
    cm = confusion_matrix(y, pred, probs.shape[1])
    f1 = per_class_f1(cm)
    return Metrics(
        windows=int(len(y)),
        accuracy=float(np.mean(pred == y)),
        macro_f1=float(np.nanmean(f1)),
        brier=brier_score(y, probs),
        ece=expected_calibration_error(y, probs, bins),
        confusion=cm.tolist(),
        f1=[None if np.isnan(v) else float(v) for v in f1],
    )


def evaluate(classifier, ds: Dataset, split: str = "test", *, stride: int | None = None,
             streams: Iterable[int] | None = None) -> Metrics:
    """Score ``classifier`` (a :class:`~syncsbc.learn.inference.Classifier`) on one split of ``ds``.

    Windows are the classifier's length; ``stride`` defaults to its training stride.
    """
    x, y = ds.windows(split, classifier.window, stride or classifier.stride, streams)
    if len(x) == 0:
        raise UserError(f"the {split} split has no windows of {classifier.window} samples", source="dataset")
    return score(y, classifier.predict_proba(x))
