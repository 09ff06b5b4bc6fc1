"""Latency and loss models: their laws, supports and per-link behaviour."""

from __future__ import annotations

import math

import numpy as np
import pytest

from syncsbc.core.rng import RandomStreams
from syncsbc.net.draws import BLOCK, Draws
from syncsbc.net.models import latency_model, loss_model
from syncsbc.scenario.network import NetworkConfig


def latency(**kw):
    return latency_model(NetworkConfig.model_validate({"latency": kw}).latency, RandomStreams(1))


def loss(**kw):
    return loss_model(NetworkConfig.model_validate({"loss": kw}).loss, RandomStreams(1))


def draws(model, n=20000):
    return np.array([model.delay(0, 1) for _ in range(n)])


@pytest.mark.parametrize(
    "spec, mean",
    [
        ({"model": "constant", "delay_s": 0.03}, 0.03),
        ({"model": "uniform", "low_s": 0.01, "high_s": 0.05}, 0.03),
        ({"model": "exponential", "min_s": 0.01, "mean_s": 0.05}, 0.05),
        ({"model": "lognormal", "min_s": 0.005, "mean_s": 0.05, "sigma": 0.8}, 0.05),
    ],
)
def test_latency_means_and_supports(spec, mean):
    model = latency(**spec)
    x = draws(model)
    lo, hi = model.support_s
    assert x.min() >= lo and x.max() <= hi
    assert x.mean() == pytest.approx(mean, rel=0.03)


def test_exponential_latency_is_memoryless_above_its_minimum():
    x = draws(latency(model="exponential", min_s=0.01, mean_s=0.05)) - 0.01
    assert np.median(x) == pytest.approx(0.04 * math.log(2), rel=0.05)


def test_per_link_base_is_seeded_per_link_and_stable():
    a = latency(model="per_link", base_low_s=0.01, base_high_s=0.03, jitter_mean_s=0.0)
    b = latency(model="per_link", base_low_s=0.01, base_high_s=0.03, jitter_mean_s=0.0)
    assert a.delay(2, 5) == a.delay(2, 5) == b.delay(2, 5)
    assert a.delay(2, 5) != a.delay(5, 2)
    bases = [a.delay(i, j) for i in range(20) for j in range(20) if i != j]
    assert 0.01 <= min(bases) and max(bases) <= 0.03
    assert np.mean(bases) == pytest.approx(0.02, abs=0.002)


def test_draws_serve_the_generators_sequence_across_block_refills():
    rng = np.random.default_rng(4)
    d = Draws(np.random.default_rng(4))
    served = d.take(3) + [d.next() for _ in range(BLOCK)] + d.take(BLOCK + 7)
    assert served == rng.random(3 + BLOCK + BLOCK + 7).tolist()


def test_bernoulli_extremes_draw_nothing_and_decide_everything():
    kept, lost = loss(model="bernoulli", p=0.0).split(0, [1, 2, 3], None)
    assert (kept, lost) == ([1, 2, 3], [])
    kept, lost = loss(model="bernoulli", p=1.0).split(0, [1, 2, 3], None)
    assert (kept, lost) == ([], [1, 2, 3])


@pytest.mark.parametrize("spec", [{"model": "logistic", "d50_m": 0.6, "width_m": 0.05}, {"model": "log_distance", "d50_m": 0.6}])
def test_distance_loss_is_half_at_d50_and_falls_with_distance(spec):
    model = loss(**spec)
    assert model.delivery_p(0.6) == pytest.approx(0.5)
    p = [model.delivery_p(d) for d in np.linspace(0.05, 2.0, 50)]
    assert all(a >= b for a, b in zip(p, p[1:]))
    assert p[0] > 0.95 and p[-1] < 0.05
    n = 20000
    kept, _ = model.split(0, list(range(n)), [0.7] * n)
    assert len(kept) / n == pytest.approx(model.delivery_p(0.7), abs=4 * math.sqrt(0.25 / n))


def test_log_distance_without_shadowing_is_a_hard_threshold():
    model = loss(model="log_distance", d50_m=0.6, shadowing_std_db=0.0)
    assert model.delivery_p(0.5999) == 1.0 and model.delivery_p(0.6001) == 0.0


def test_gilbert_elliott_loss_comes_in_bursts_at_the_stationary_rate():
    g2b, b2g, lb = 0.05, 0.2, 0.9
    model = loss(model="gilbert_elliott", p_good_to_bad=g2b, p_bad_to_good=b2g, loss_good=0.0, loss_bad=lb)
    lost = []
    for _ in range(40000):
        lost.append(bool(model.split(0, [1], None)[1]))
    lost = np.array(lost)
    rate = g2b / (g2b + b2g) * lb
    assert lost.mean() == pytest.approx(rate, rel=0.1)
    # Bursty: a loss follows a loss far more often than the marginal rate.
    after_loss = lost[1:][lost[:-1]].mean()
    assert after_loss > 2 * rate
    # Links are independent chains.
    other = [bool(model.split(3, [4], None)[1]) for _ in range(2000)]
    assert model.bad.keys() >= {(0, 1), (3, 4)} and 0 < np.mean(other) < 1


# --------------------------------------------------------------------------- the section -> model maps

#: One section of each type (non-default values where they matter) and the runtime model it must build.
_LATENCY_CASES = {
    "constant": ({"model": "constant", "delay_s": 0.02, "per": "copy"}, "FixedLatency"),
    "uniform": ({"model": "uniform", "low_s": 0.01, "high_s": 0.02}, "DrawnLatency"),
    "exponential": ({"model": "exponential", "min_s": 0.01, "mean_s": 0.02}, "DrawnLatency"),
    "lognormal": ({"model": "lognormal", "min_s": 0.01, "mean_s": 0.02}, "DrawnLatency"),
    "per_link": ({"model": "per_link", "base_low_s": 0.01, "base_high_s": 0.02, "jitter_mean_s": 0.0}, "LinkLatency"),
}
_LOSS_CASES = {
    "bernoulli": ({"model": "bernoulli", "p": 0.25}, "Bernoulli"),
    "logistic": ({"model": "logistic"}, "Logistic"),
    "log_distance": ({"model": "log_distance"}, "LogDistance"),
    "gilbert_elliott": ({"model": "gilbert_elliott"}, "GilbertElliott"),
}


def test_every_section_type_has_exactly_one_runtime_model():
    from syncsbc.net.models import LATENCY_MODELS, LOSS_MODELS
    from syncsbc.scenario.network import LATENCY_SECTIONS, LOSS_SECTIONS

    assert set(LATENCY_MODELS) == set(LATENCY_SECTIONS) and len(LATENCY_SECTIONS) == len(_LATENCY_CASES)
    assert set(LOSS_MODELS) == set(LOSS_SECTIONS) and len(LOSS_SECTIONS) == len(_LOSS_CASES)
    assert {cls.model_fields["model"].default for cls in LATENCY_SECTIONS} == set(_LATENCY_CASES)
    assert {cls.model_fields["model"].default for cls in LOSS_SECTIONS} == set(_LOSS_CASES)


@pytest.mark.parametrize("name", sorted(_LATENCY_CASES))
def test_each_latency_section_builds_its_model_with_its_values(name):
    spec, runtime = _LATENCY_CASES[name]
    model = latency(**spec)
    assert type(model).__name__ == runtime
    section = NetworkConfig.model_validate({"latency": spec}).latency
    assert model.support_s == section.support_s()
    assert model.per_copy == (section.per == "copy")
    x = draws(model, 2000)
    assert x.min() >= section.support_s()[0] and x.max() <= section.support_s()[1]
    assert x.mean() == pytest.approx(0.02 if name in ("constant", "exponential", "lognormal") else 0.015, rel=0.1)


@pytest.mark.parametrize("name", sorted(_LOSS_CASES))
def test_each_loss_section_builds_its_model_from_the_loss_stream(name):
    spec, runtime = _LOSS_CASES[name]
    a, b = loss(**spec), loss(**spec)
    assert type(a).__name__ == runtime
    receivers, dists = list(range(400)), [0.68] * 400
    kept_a, lost_a = a.split(0, receivers, dists)
    assert (kept_a, lost_a) == b.split(0, receivers, dists)  # seeded: the same stream, the same decisions
    assert 0 < len(lost_a) < 400 and sorted([*kept_a, *lost_a]) == receivers


def test_a_section_without_a_runtime_model_is_refused():
    from syncsbc.scenario.base import Section

    class Teleport(Section):
        model: str = "teleport"

    with pytest.raises(TypeError, match="no runtime model for the section Teleport"):
        latency_model(Teleport(), RandomStreams(1))
    with pytest.raises(TypeError, match="Teleport"):
        loss_model(Teleport(), RandomStreams(1))
