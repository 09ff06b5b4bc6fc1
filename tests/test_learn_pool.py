"""The TCN's valid pooling (``pool="valid"``): it averages only the positions whose receptive field lies inside
the window, so streamed predictions equal the windowed pass (max abs difference <= 1e-5) with no prefix
recomputed: random streams, window boundaries, strides shorter and longer than the window, late boots and
restarts. The option is a hyperparameter saved in the checkpoint; the default stays ``all``."""

import numpy as np
import pytest
import torch

from syncsbc.learn.checkpoint import Checkpoint, load_checkpoint, make_header, save_checkpoint
from syncsbc.learn.inference import Classifier, StreamingClassifier, WindowClassifier
from syncsbc.learn.models import build_model
from syncsbc.learn.streaming import TCNStream

torch.set_num_threads(1)


def _tcn(window: int, stride: int, seed: int, pool: str = "valid") -> Classifier:
    torch.manual_seed(seed)
    m = build_model("tcn", width=8, dilations=(1, 2, 4), pool=pool).eval()
    for p in m.parameters():  # larger weights than the init, so every unit matters
        p.data.mul_(2.0)
    h = make_header(m, window=window, stride=stride, sample_rate_hz=22.0, mean_m=0.7, std_m=0.3, training={})
    return Classifier(Checkpoint(m, h), max_batch=3)


def _drive(wc, data, boot, resets):
    """Push ``data[k - boot[r], r]`` for every robot booted by step k, reset the robots listed at a step,
    flush every third step; (robot, step, probs) per prediction."""
    out, seen = [], np.zeros(data.shape[1], dtype=np.int64)
    for k in range(data.shape[0]):
        for r in resets.get(k, []):
            wc.reset(np.array([r]))
        robots = np.flatnonzero(k >= boot)
        wc.push_many(robots, data[seen[robots], robots])
        seen[robots] += 1
        if k % 3 == 2 or k == data.shape[0] - 1:
            p = wc.flush()
            out += [(r, k, q) for r, q in zip(p.robots.tolist(), p.probs)]
    return out


@pytest.mark.parametrize("seed,window,stride", [(0, 40, 5), (1, 33, 7), (2, 29, 1), (3, 40, 13), (4, 30, 45)])
def test_valid_pool_streaming_equals_windowed(seed, window, stride):
    clf = _tcn(window, stride, seed)
    assert TCNStream(clf.model).receptive_field == clf.model.receptive_field == 29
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


def test_valid_pool_is_the_mean_of_the_unpadded_positions_and_differs_from_all():
    valid, full = _tcn(40, 5, 9), _tcn(40, 5, 9, pool="all")
    x = torch.from_numpy(np.random.default_rng(9).uniform(-2, 2, size=(4, 40)).astype(np.float32))
    with torch.inference_mode():
        h = valid.model.blocks(x.unsqueeze(1))
        assert torch.allclose(valid.model(x), valid.model.head(h[:, :, 28:].mean(dim=2)))
        assert (valid.model(x) - full.model(x)).abs().max() > 1e-3  # the padded prefix is left out
    with pytest.raises(ValueError, match="at least 29 samples"):
        valid.model(x[:, :20])
    with pytest.raises(ValueError, match="pool"):
        build_model("tcn", width=8, pool="max")


def test_pool_is_saved_in_the_checkpoint_and_all_stays_the_default(tmp_path):
    torch.manual_seed(3)
    m = build_model("tcn", width=8, pool="valid").eval()  # the paper's dilations: R = 125
    h = make_header(m, window=130, stride=5, sample_rate_hz=22.0, mean_m=0.7, std_m=0.3, training={})
    back = load_checkpoint(save_checkpoint(tmp_path / "v.safetensors", m, h))
    assert back.header["model"]["pool"] == "valid" and back.model.pool == "valid"
    x = torch.rand(2, 130)
    with torch.inference_mode():
        assert torch.equal(back.model(x), m(x))
    plain = build_model("tcn", width=8)
    assert plain.pool == "all" and "pool" not in plain.config
