"""Streaming TCN inference equals the windowed forward pass of the same model (max abs difference <= 1e-5):
random streams, window boundaries, strides shorter and longer than the window, robots that boot late,
restarts, a robot pushed several times in one call; and the bundled model on its own window."""

import numpy as np
import pytest
import torch

from syncsbc.learn.checkpoint import Checkpoint, make_header
from syncsbc.learn.inference import Classifier, StreamingClassifier, WindowClassifier, load_classifier, streamable
from syncsbc.learn.models import build_model
from syncsbc.learn.runtime import make_window_classifier
from syncsbc.learn.streaming import TCNStream
from syncsbc.learn.synthetic import synthetic_stream
from syncsbc.scenario.classifier import ClassifierConfig

torch.set_num_threads(1)


def _tcn(window: int, stride: int, seed: int, dilations=(1, 2, 4), pool: str = "all") -> Classifier:
    torch.manual_seed(seed)
    m = build_model("tcn", width=8, dilations=dilations, pool=pool).eval()
    for p in m.parameters():  # larger weights than the init, so every unit and the padding matter
        p.data.mul_(2.0)
    h = make_header(m, window=window, stride=stride, sample_rate_hz=22.0, mean_m=0.7, std_m=0.3, training={})
    return Classifier(Checkpoint(m, h), max_batch=3)


def _drive(wc, data: np.ndarray, boot: np.ndarray, resets: dict[int, list[int]]) -> list[tuple[int, int, np.ndarray]]:
    """Push ``data[k - boot[r], r]`` for every robot booted by step k; reset robots listed at a step.
    Returns (robot, step, probs) per prediction; a flush every few steps, so windows queue up."""
    out, steps, n = [], data.shape[0], data.shape[1]
    seen = np.zeros(n, dtype=np.int64)
    for k in range(steps):
        for r in resets.get(k, []):
            wc.reset(np.array([r]))
        robots = np.flatnonzero(k >= boot)
        wc.push_many(robots, data[seen[robots], robots])
        seen[robots] += 1
        if k % 3 == 2 or k == steps - 1:
            p = wc.flush()
            out += [(r, k, q) for r, q in zip(p.robots.tolist(), p.probs)]
    return out


@pytest.mark.parametrize("pool", ["all", "valid"])  # valid: no padded prefix to recompute (tests/test_learn_pool.py)
@pytest.mark.parametrize("seed,window,stride", [(0, 40, 5), (1, 33, 7), (2, 29, 1), (3, 40, 13), (4, 30, 45)])
def test_streaming_equals_windowed(seed, window, stride, pool):
    clf = _tcn(window, stride, seed, pool=pool)
    assert TCNStream(clf.model).receptive_field == clf.model.receptive_field == 29  # 1 + 2 * 2 * (1 + 2 + 4)
    rng = np.random.default_rng(seed)
    n, steps = 5, 4 * window + 3 * stride
    data = rng.uniform(0.05, 1.8, size=(steps, n)).astype(np.float32)
    boot = np.array([0, 0, 1, rng.integers(2, window), rng.integers(window, 2 * window)])  # two boot late
    resets = {int(rng.integers(window, 3 * window)): [1], int(rng.integers(2 * window, 3 * window)): [2, 4]}
    windowed = _drive(WindowClassifier(clf, n), data, boot, resets)
    streaming = _drive(StreamingClassifier(clf, n), data, boot, resets)
    assert len(windowed) > 2 * n
    assert [(r, k) for r, k, _ in streaming] == [(r, k) for r, k, _ in windowed]
    diff = np.abs(np.stack([p for *_, p in streaming]) - np.stack([p for *_, p in windowed]))
    assert diff.max() <= 1e-5


def test_repeated_robot_in_one_push_and_the_padded_prefix_matters():
    clf = _tcn(35, 4, 7)
    rng = np.random.default_rng(7)
    x = rng.uniform(0.05, 1.8, size=200).astype(np.float32)
    a, b = WindowClassifier(clf, 2), StreamingClassifier(clf, 2)
    for wc in (a, b):
        for j in range(0, 200, 10):  # ten samples of robot 1 per call
            wc.push_many(np.ones(10, dtype=np.int64), x[j:j + 10])
    pa, pb = a.flush(), b.flush()
    assert len(pa.robots) == len(pb.robots) == (200 - 35) // 4 + 1
    assert np.abs(pa.probs - pb.probs).max() <= 1e-5
    # pooling the stream's outputs alone (no prefix recomputed from the zero-padded window) is not the model
    net = TCNStream(clf.model)
    with torch.inference_mode():
        xs = ((torch.from_numpy(x[None, None, :35]) - 0.7) / 0.3)
        full = net.run(xs, [torch.zeros(1, c, l) for c, l in net.contexts])[0]
        stream_only = torch.softmax(clf.model.head(full[:, :, 28:].mean(dim=2)), dim=1).numpy()
    assert np.abs(stream_only - pa.probs[0]).max() > 1e-3


def test_bundled_model_streams_exactly():
    clf = load_classifier("builtin")
    assert streamable(clf) and TCNStream(clf.model).receptive_field == 125
    rng = np.random.default_rng(3)
    n, steps = 3, clf.window + 3 * clf.stride
    data = np.stack([synthetic_stream(c, steps, clf.sample_rate_hz, rng) for c in range(n)], axis=1)
    boot = np.array([0, 11, 45])
    windowed = _drive(WindowClassifier(clf, n), data, boot, {})
    streaming = _drive(StreamingClassifier(clf, n), data, boot, {})
    assert len(windowed) == 4 + 3 + 2
    diff = np.abs(np.stack([p for *_, p in streaming]) - np.stack([p for *_, p in windowed]))
    assert diff.max() <= 1e-5


def test_what_streams_and_the_scenario_option(tmp_path):
    assert not streamable(_tcn(28, 4, 0))  # window shorter than the receptive field
    gru = build_model("gru", width=8).eval()
    assert not streamable(Classifier(Checkpoint(gru, make_header(gru, window=40, stride=5, sample_rate_hz=22.0,
                                                                  mean_m=0.7, std_m=0.3, training={}))))
    with pytest.raises(ValueError, match="TCN"):
        StreamingClassifier(_tcn(28, 4, 0), 2)
    rng = np.random.default_rng(0)
    for mode, cls in (("streaming", StreamingClassifier), ("windowed", WindowClassifier)):
        wc = make_window_classifier(ClassifierConfig(inference=mode), 3, 22.0, rng)
        assert type(wc) is cls and wc.inference == mode
    oracle = make_window_classifier(ClassifierConfig(model="oracle"), 3, 22.0, rng)
    assert type(oracle) is WindowClassifier
    with pytest.raises(ValueError, match="inference"):
        ClassifierConfig(inference="fast")
