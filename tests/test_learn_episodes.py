"""Episode generation: stabilized part only, one labelled stream per robot, variants, convergence policy."""

from types import SimpleNamespace

import numpy as np
import pytest

from syncsbc.errors import UserError
from syncsbc.pipeline.episodes import DatagenConfig, generate, variant
from syncsbc.core.controllers import KNOWN_CONTROLLERS


def test_variants_are_seeded_and_keep_signs():
    parent = KNOWN_CONTROLLERS["D3"]
    a, b = variant(parent, 1, 0.1, seed=0), variant(parent, 1, 0.1, seed=0)
    assert a == b and a != variant(parent, 2, 0.1, seed=0) and a != variant(parent, 1, 0.1, seed=1)
    p = np.array([parent.v_f_mps, parent.omega_f_radps, parent.v_t_mps, parent.omega_t_radps])
    q = np.array([a.v_f_mps, a.omega_f_radps, a.v_t_mps, a.omega_t_radps])
    assert np.all(np.sign(p) == np.sign(q)) and not np.allclose(p, q)
    assert a.behavior == parent.behavior and a.name == "D3v1"


def _fake_simulate(t_gt):
    """A stand-in for the kernel: 2 robots at 10 Hz for the scenario's duration, t_GT per controller name."""

    def simulate(sc):
        t = np.arange(0, sc.duration_s, 0.1)
        name = sc.behavior.schedule[0].controller
        name = name if isinstance(name, str) else name.name
        seg = SimpleNamespace(t_gt_s=t_gt(name), behavior=None)
        return SimpleNamespace(tof=[(t, t + 1000 * i) for i in range(sc.robots.count)], segments=[seg])

    return simulate


def test_stabilized_part_and_policy(monkeypatch):
    gts = {"C1": 12.0, "A1": None}
    monkeypatch.setattr("syncsbc.pipeline.simulation.simulate", _fake_simulate(lambda n: gts.get(n, 3.0)))
    cfg = DatagenConfig(controllers=["C1", "A1", "D1"], seeds=[0], robots=[2], duration_s=60, min_start_s=5,
                        settle_s=1.0, overrides=["sensor.rate_hz=10"], window=10, stride=5)
    ds = generate(cfg)
    eps = ds.manifest["episodes"]
    assert [e["kept"] for e in eps] == [True, False, True]  # A1 never converged: skipped
    assert [e["start_s"] for e in eps if e["kept"]] == [13.0, 5.0]  # max(t_GT + settle, min_start)
    recs = ds.manifest["streams"]
    assert [(r["controller"], r["robot"], r["behavior"]) for r in recs] == [
        ("C1", 0, "cyclic_pursuit"), ("C1", 1, "cyclic_pursuit"), ("D1", 0, "dispersal"), ("D1", 1, "dispersal")]
    first = [s for s in ds.segments if s.stream == 0]
    assert first[0].samples[0] == pytest.approx(13.0) and sum(len(s.samples) for s in first) == recs[0]["samples"]
    assert ds.sample_rate_hz == 10.0
    keep = generate(DatagenConfig(**{**cfg.__dict__, "unconverged": "keep"}))
    assert [e["start_s"] for e in keep.manifest["episodes"]] == [13.0, 5.0, 5.0]


def test_unconverged_variants_are_rejected(monkeypatch):
    monkeypatch.setattr("syncsbc.pipeline.simulation.simulate", _fake_simulate(lambda n: None if "v" in n else 1.0))
    cfg = DatagenConfig(controllers=["C2"], seeds=[0, 1], robots=[2], duration_s=30, min_start_s=5, variants=2,
                        unconverged="keep")
    ds = generate(cfg)
    kept = [(e["controller"], e["kept"]) for e in ds.manifest["episodes"]]
    assert kept == [("C2", True)] * 2 + [("C2v1", False)] * 2 + [("C2v2", False)] * 2
    assert cfg.episode_count() == 6


def test_nothing_converged_is_a_user_error(monkeypatch):
    monkeypatch.setattr("syncsbc.pipeline.simulation.simulate", _fake_simulate(lambda n: None))
    with pytest.raises(UserError, match="no episode"):
        generate(DatagenConfig(controllers=["A2"], seeds=[0], robots=[2], duration_s=30, min_start_s=5))
    with pytest.raises(UserError, match="unknown controller"):
        DatagenConfig(controllers=["Z9"])


def test_a_short_real_run():
    cfg = DatagenConfig(controllers=["D1"], seeds=[0], robots=[2], duration_s=20, min_start_s=5,
                        unconverged="keep", window=40, stride=10)
    ds = generate(cfg)
    assert len(ds.manifest["streams"]) == 2
    x = np.concatenate([s.samples for s in ds.segments])
    assert np.all(np.isfinite(x)) and x.min() >= 0
    assert ds.manifest["streams"][0]["samples"] == pytest.approx(15 * 22, abs=2)
