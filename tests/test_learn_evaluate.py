"""Metrics: accuracy, macro F1, Brier, ECE (15 bins), confusion matrix, on hand-checked cases."""

import numpy as np
import pytest

from syncsbc.learn.evaluate import ECE_BINS, brier_score, confusion_matrix, expected_calibration_error, score


def test_perfect_predictions():
    y = np.array([0, 1, 2, 2])
    p = np.eye(3)[y]
    m = score(y, p)
    assert (m.accuracy, m.macro_f1, m.brier, m.ece) == (1.0, 1.0, 0.0, 0.0)
    assert m.confusion == [[1, 0, 0], [0, 1, 0], [0, 0, 2]]


def test_uniform_brier_and_confusion_orientation():
    assert brier_score(np.array([0, 1]), np.full((2, 3), 1 / 3)) == pytest.approx(2 / 3)
    cm = confusion_matrix(np.array([0, 0, 1]), np.array([1, 1, 1]))
    assert cm[0, 1] == 2 and cm[1, 1] == 1 and cm.sum() == 3  # rows true, columns predicted


def test_macro_f1_by_hand():
    y = np.array([0, 0, 1, 1])
    p = np.eye(3)[[0, 1, 1, 1]]
    # class 0: P 1, R 0.5 -> 2/3; class 1: P 2/3, R 1 -> 0.8; class 2 absent everywhere -> excluded
    m = score(y, p)
    assert m.macro_f1 == pytest.approx((2 / 3 + 0.8) / 2)
    assert m.f1[2] is None


def test_ece_by_hand():
    assert ECE_BINS == 15
    # confidences 0.9 (right) and 0.6 (wrong) fall in different bins: (0.1 * 1 + 0.6 * 1) / 2
    p = np.array([[0.9, 0.05, 0.05], [0.6, 0.4, 0.0]])
    y = np.array([0, 1])
    assert expected_calibration_error(y, p) == pytest.approx((0.1 + 0.6) / 2)
    # one bin: mean confidence 0.75, accuracy 0.5 -> 0.25
    assert expected_calibration_error(y, p, bins=1) == pytest.approx(0.25)


def test_empty_is_an_error():
    with pytest.raises(ValueError):
        score(np.zeros(0, int), np.zeros((0, 3)))
