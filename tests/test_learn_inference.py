"""WindowClassifier: due times, window contents, batched == one-at-a-time, the oracle, the scenario factory."""

import numpy as np
import pytest
import torch

from syncsbc.errors import UserError
from syncsbc.learn.checkpoint import Checkpoint, make_header, save_checkpoint
from syncsbc.learn.inference import Classifier, WindowClassifier, load_classifier
from syncsbc.learn.models import build_model
from syncsbc.learn.oracle import OracleModel
from syncsbc.learn.runtime import make_window_classifier
from syncsbc.scenario.classifier import ClassifierConfig, OracleConfig

torch.set_num_threads(1)
T, S = 24, 5


@pytest.fixture(scope="module", params=["tcn", "gru", "transformer"])
def clf(request):
    torch.manual_seed(0)
    m = build_model(request.param, width=8, **({"heads": 2, "patch": 4} if request.param == "transformer" else {}))
    m.eval()
    h = make_header(m, window=T, stride=S, sample_rate_hz=22.0, mean_m=0.7, std_m=0.3, training={})
    return Classifier(Checkpoint(m, h))


class _Recorder:
    """A model that records the windows it is given and returns their mean as 'probabilities'."""

    classes = ("a", "b", "c")
    window, stride = T, S

    def __init__(self):
        self.calls = []

    def predict_proba(self, w, truth=None):
        self.calls.append(np.array(w))
        return np.repeat(w.mean(axis=1, keepdims=True), 3, axis=1).astype(np.float32)


def test_due_times_and_window_contents():
    rec = _Recorder()
    wc = WindowClassifier(rec, n_robots=2)
    due_at = [k for k in range(1, 60) if wc.push(0, float(k), time_s=k * 0.1)]
    assert due_at == list(range(T, 60, S))
    assert wc.pending == len(due_at)
    preds = wc.flush()
    assert len(rec.calls) == 1  # one batch for everything pending
    windows = rec.calls[0]
    for k, w in zip(due_at, windows):
        assert np.array_equal(w, np.arange(k - T + 1, k + 1, dtype=np.float32))  # the last T samples, oldest first
    assert list(preds.robots) == [0] * len(due_at)
    assert np.allclose(preds.times_s, np.array(due_at) * 0.1)
    assert wc.flush().robots.size == 0 and wc.pending == 0


def test_batched_equals_one_at_a_time(clf):
    n, steps = 8, T + 3 * S
    rng = np.random.default_rng(0)
    data = rng.uniform(0.05, 1.8, size=(steps, n)).astype(np.float32)
    phase = rng.integers(0, S, size=n)  # robots start at different moments
    wc = WindowClassifier(clf, n_robots=n)
    batched, single = [], []
    for k in range(steps):
        robots = np.flatnonzero(k >= phase)
        wc.push_many(robots, data[k - phase[robots], robots], times_s=np.full(len(robots), k * 0.045))
        out = wc.flush()
        batched += list(zip(out.robots, out.probs))
    for r in range(n):
        stream = data[: steps - phase[r], r]
        for end in range(T, len(stream) + 1, S):
            single.append((r, clf.predict_proba(stream[end - T:end][None])[0]))
    assert len(batched) == len(single) > n
    by_robot_b = {r: [p for rr, p in batched if rr == r] for r in range(n)}
    by_robot_s = {r: [p for rr, p in single if rr == r] for r in range(n)}
    for r in range(n):
        assert np.allclose(np.stack(by_robot_b[r]), np.stack(by_robot_s[r]), atol=1e-5, rtol=0)


def test_push_many_with_repeats_equals_sequential():
    a, b = WindowClassifier(_Recorder(), 3), WindowClassifier(_Recorder(), 3)
    rng = np.random.default_rng(1)
    robots = rng.integers(0, 3, size=200)
    xs = rng.uniform(size=200)
    a.push_many(robots, xs)
    for r, x in zip(robots, xs):
        b.push(int(r), float(x))
    pa, pb = a.flush(), b.flush()
    assert np.array_equal(pa.robots, pb.robots) and np.array_equal(pa.probs, pb.probs)
    with pytest.raises(IndexError):
        a.push(3, 1.0)


def test_reset_restarts_a_robot():
    wc = WindowClassifier(_Recorder(), 1)
    for k in range(T - 1):
        wc.push(0, 1.0)
    wc.reset([0])
    assert wc.samples_seen(0) == 0 and not any(wc.push(0, 1.0) for _ in range(T - 1))


def test_oracle_is_the_truth_without_noise_and_seeded():
    m = OracleModel(OracleConfig(accuracy=1.0, spread=0.0), np.random.default_rng(0), window=4, stride=2)
    wc = WindowClassifier(m, 3)
    for k in range(8):
        wc.push_many([0, 1, 2], [0.5, 0.5, 0.5], truth=[2, 0, 1])
    p = wc.flush()
    assert np.array_equal(p.probs.argmax(1), np.array([2, 0, 1] * (len(p.robots) // 3)))
    assert np.allclose(p.probs.max(1), 1.0)

    def draws(seed):
        o = OracleModel(OracleConfig(accuracy=0.6, spread=0.3), np.random.default_rng(seed))
        return o.predict_proba(np.zeros((500, 1)), np.zeros(500, np.int64))

    d = draws(5)
    assert np.array_equal(d, draws(5)) and not np.array_equal(d, draws(6))
    assert np.allclose(d.sum(1), 1.0, atol=1e-6)
    assert 0.5 < np.mean(d.argmax(1) == 0) < 0.7  # accuracy 0.6 (500 seeded draws)


def test_oracle_confusion_matrix():
    cm = [[0.0, 1.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]
    o = OracleModel(OracleConfig(confusion=cm, spread=0.1), np.random.default_rng(0))
    p = o.predict_proba(np.zeros((3, 1)), np.array([0, 1, 2]))
    assert list(p.argmax(1)) == [1, 1, 0]
    with pytest.raises(ValueError):
        OracleConfig(confusion=[[0.5, 0.5, 0.5]] * 3)


def test_factory_checks_window_and_rate(tmp_path, clf):
    path = save_checkpoint(tmp_path / "m.safetensors", clf.model, clf.checkpoint.header)
    rng = np.random.default_rng(0)
    wc = make_window_classifier(ClassifierConfig(model=str(path), stride=2), 4, 22.0, rng)
    assert (wc.window, wc.stride, wc.n_robots) == (T, 2, 4)
    with pytest.raises(UserError, match="does not match the checkpoint"):
        make_window_classifier(ClassifierConfig(model=str(path), window=T + 1), 4, 22.0, rng)
    with pytest.raises(UserError, match="sensor.rate_hz"):
        make_window_classifier(ClassifierConfig(model=str(path)), 4, 10.0, rng)
    with pytest.raises(UserError, match="not found"):
        make_window_classifier(ClassifierConfig(model=str(tmp_path / "x.pt")), 4, 22.0, rng)
    oracle = make_window_classifier(ClassifierConfig(model="oracle"), 4, 22.0, rng)
    assert (oracle.window, oracle.stride) == (600, 30)
    assert isinstance(load_classifier(path), Classifier)


def test_scenario_section_defaults():
    from syncsbc.scenario import Scenario

    c = Scenario().classifier
    assert (c.model, c.window, c.stride, c.max_batch) == ("builtin", None, None, 64)
    with pytest.raises(ValueError):
        ClassifierConfig(bogus=1)
