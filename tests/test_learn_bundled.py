"""The bundled TCN: loads as 'builtin', matches its model card, and still reaches the card's accuracy on
freshly simulated episodes (the card's fresh-check set, regenerated here from its datagen settings)."""

import json

import pytest
import torch

from syncsbc.learn.evaluate import evaluate
from syncsbc.learn.inference import BUILTIN_PATH, load_classifier
from syncsbc.pipeline.episodes import DatagenConfig, generate

torch.set_num_threads(1)
CARD = json.loads(BUILTIN_PATH.with_suffix(".json").read_text())


def test_bundled_checkpoint_matches_the_paper_and_its_card():
    clf = load_classifier("builtin")
    h = clf.checkpoint.header
    # the paper's TCN (kernel 3, dilations 1-16) at 32 filters, pooled over its valid positions (docs/classifier.md)
    assert h["model"]["arch"] == "tcn" and h["model"]["width"] == 32 and h["model"].get("pool") == "valid"
    assert (clf.window, clf.stride, clf.sample_rate_hz) == (600, 30, 22.0)
    assert BUILTIN_PATH.stat().st_size < 4_000_000
    assert h["training"]["dataset_info"]["seeds"] == CARD["trained_on"]["datagen"]["seeds"]
    assert CARD["test"]["accuracy"] >= 0.95  # the paper's claim, on held-out test segments
    # trained on randomised conditions, and the card records their spans
    cond = CARD["trained_on"]["conditions"]
    assert cond["robots"] == [4, 16] and cond["placement"] == ["grid", "random"]
    assert cond["arena_w_m"][0] < 1.3 and cond["arena_w_m"][1] > 2.5 and cond["noise_frac"][1] > 0.05


def test_bundled_model_on_fresh_episodes():
    fc = CARD["fresh_check"]
    assert not set(fc["datagen"]["seeds"]) & set(CARD["trained_on"]["datagen"]["seeds"])
    ds = generate(DatagenConfig(**fc["datagen"]))
    m = evaluate(load_classifier("builtin"), ds, fc["split"], stride=fc["stride"])
    assert m.windows == pytest.approx(fc["windows"], rel=0.05)
    assert m.accuracy >= fc["accuracy"] - 0.02
