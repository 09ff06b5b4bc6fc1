"""The TCN's valid pooling (``pool="valid"``): it averages only the positions whose receptive field lies inside
the window, so streamed predictions equal the windowed pass (max abs difference <= 1e-5) with no prefix
recomputed: tests/test_learn_streaming.py drives both pools through random streams, window boundaries,
strides shorter and longer than the window, late boots and restarts. Here: what valid pooling computes, and
that it is a hyperparameter saved in the checkpoint; the default stays ``all``."""

import numpy as np
import pytest
import torch

from syncsbc.learn.checkpoint import Checkpoint, load_checkpoint, make_header, save_checkpoint
from syncsbc.learn.inference import Classifier
from syncsbc.learn.models import build_model

torch.set_num_threads(1)


def _tcn(window: int, stride: int, seed: int, pool: str = "valid") -> Classifier:
    torch.manual_seed(seed)
    m = build_model("tcn", width=8, dilations=(1, 2, 4), pool=pool).eval()
    for p in m.parameters():  # larger weights than the init, so every unit matters
        p.data.mul_(2.0)
    h = make_header(m, window=window, stride=stride, sample_rate_hz=22.0, mean_m=0.7, std_m=0.3, training={})
    return Classifier(Checkpoint(m, h), max_batch=3)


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
