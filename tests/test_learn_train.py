"""Training: learns separable synthetic classes, is deterministic under a seed, stops early, leaves global RNG alone."""

import numpy as np
import pytest
import torch

from syncsbc.errors import UserError
from syncsbc.learn.checkpoint import Checkpoint
from syncsbc.learn.evaluate import evaluate
from syncsbc.learn.inference import Classifier
from syncsbc.learn.synthetic import synthetic_dataset
from syncsbc.learn.train import TrainConfig, train

torch.set_num_threads(1)
CFG = TrainConfig(arch="tcn", width=8, window=32, stride=8, epochs=6, batch_size=32, lr=1e-2, patience=3, seed=3)


@pytest.fixture(scope="module")
def ds():
    return synthetic_dataset(streams_per_class=3, samples=400, seed=1)


def test_learns_and_records_its_settings(ds):
    res = train(ds, CFG)
    m = evaluate(Classifier(Checkpoint(res.model, res.header)), ds, "test")
    assert m.accuracy >= 0.8
    h = res.header
    assert (h["window"], h["stride"], h["sample_rate_hz"]) == (32, 8, 22.0)
    assert h["classes"] == ["aggregation", "cyclic_pursuit", "dispersal"]
    train_samples = np.concatenate([s.samples for s in ds.split("train")])
    assert h["normalisation"]["mean_m"] == pytest.approx(float(train_samples.mean()))
    assert h["training"]["best_epoch"] == res.best_epoch and res.train_windows_per_s > 0


def test_deterministic_and_leaves_global_rng_alone(ds):
    torch.manual_seed(123)
    before = torch.get_rng_state()
    cfg = TrainConfig(**{**CFG.__dict__, "epochs": 2})
    a, b = train(ds, cfg), train(ds, cfg)
    assert torch.equal(torch.get_rng_state(), before)
    for k, v in a.model.state_dict().items():
        assert torch.equal(v, b.model.state_dict()[k]), k
    c = train(ds, TrainConfig(**{**cfg.__dict__, "seed": 4}))
    assert not all(torch.equal(v, c.model.state_dict()[k]) for k, v in a.model.state_dict().items())


def test_early_stopping(ds):
    # lr 0: the validation loss never improves after epoch 1, so training stops after 1 + patience epochs.
    res = train(ds, TrainConfig(**{**CFG.__dict__, "lr": 0.0, "epochs": 10, "patience": 2}))
    assert res.best_epoch == 1 and len(res.history) == 3


def test_stream_filter_and_short_splits(ds):
    only = ds.streams_where(behavior="dispersal")
    res = train(ds, TrainConfig(**{**CFG.__dict__, "epochs": 1}), streams=only)
    assert res.header["training"]["windows"]["train"] == len(ds.windows("train", 32, 8, only)[0])
    sub = train(ds, TrainConfig(**{**CFG.__dict__, "epochs": 1, "train_stride": 16}))
    assert sub.header["training"]["windows"]["train"] == len(ds.windows("train", 32, 16)[0])
    assert sub.header["stride"] == 8  # the inference stride is kept
    with pytest.raises(UserError, match="val split has no windows"):
        train(ds, TrainConfig(**{**CFG.__dict__, "window": 100}))
