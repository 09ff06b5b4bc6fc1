"""Datagen over the conditions a scenario may change (arena sides, swarm size, placement, sensor noise): drawn
per episode from seeded streams, recorded per episode and stream and as the dataset's spans, copied by
`syncsbc train` into the model card whose ranges the out-of-distribution warning reads."""

import json
from types import SimpleNamespace

import numpy as np
import pytest

import syncsbc
from syncsbc.cli import main
from syncsbc.errors import UserError
from syncsbc.learn.card import check_scenario, conditions_of, training_ranges
from syncsbc.pipeline.episodes import DatagenConfig, draw_condition, generate

RANGED = dict(controllers=["C1", "D1", "A1"], seeds=[0, 1], duration_s=30, min_start_s=5, unconverged="keep",
              overrides=["sensor.rate_hz=10"], window=10, stride=5, arena_width_m=(1.2, 2.6), aspect=(1.0, 1.6),
              robot_range=(4, 16), placement="both", noise_frac=(0.01, 0.05), condition_seed=3)


def _fake_simulate(calls):
    """A stand-in for the kernel that records each scenario: its robots read 10 Hz for the duration."""

    def simulate(sc):
        calls.append(sc)
        t = np.arange(0, sc.duration_s, 0.1)
        return SimpleNamespace(tof=[(t, np.full(len(t), 0.5 + i)) for i in range(sc.robots.count)],
                               segments=[SimpleNamespace(t_gt_s=1.0)])

    return simulate


def test_conditions_are_drawn_per_episode_within_the_ranges_and_recorded(monkeypatch):
    calls = []
    monkeypatch.setattr("syncsbc.pipeline.simulation.simulate", _fake_simulate(calls))
    ds = generate(DatagenConfig(**RANGED))
    eps = ds.manifest["episodes"]
    assert len(eps) == len(calls) == 6
    for ep, sc in zip(eps, calls):
        w, h = sc.arena.width_m, sc.arena.height_m
        assert 1.2 <= w <= 2.6 and 1.0 - 1e-3 <= w / h <= 1.6 + 1e-3 and not sc.arena.scale_with_robots
        assert 4 <= sc.robots.count <= 16 and 0.01 <= sc.sensor.noise_frac <= 0.05
        assert (ep["arena_w_m"], ep["arena_h_m"], ep["n_robots"], ep["noise_frac"], ep["placement"]) == (
            w, h, sc.robots.count, sc.sensor.noise_frac, sc.robots.placement.kind)
    assert len({(e["arena_w_m"], e["n_robots"]) for e in eps}) == 6  # each episode its own draw
    recs = ds.manifest["streams"]
    assert len(recs) == sum(e["n_robots"] for e in eps)
    assert all(r["arena_w_m"] == eps[r["episode"]]["arena_w_m"] for r in recs)
    cond = ds.manifest["conditions"]
    assert cond == conditions_of(eps)
    assert cond["robots"] == [min(e["n_robots"] for e in eps), max(e["n_robots"] for e in eps)]
    assert set(cond["placement"]) <= {"grid", "random"}
    assert ds.manifest["datagen"]["robot_range"] == (4, 16) and ds.manifest["robots"] == sorted(
        {e["n_robots"] for e in eps})


def test_draws_are_seeded_and_independent_per_quantity(monkeypatch):
    monkeypatch.setattr("syncsbc.pipeline.simulation.simulate", _fake_simulate([]))
    a = generate(DatagenConfig(**RANGED)).manifest["episodes"]
    b = generate(DatagenConfig(**RANGED)).manifest["episodes"]
    assert a == b
    c = generate(DatagenConfig(**{**RANGED, "condition_seed": 4})).manifest["episodes"]
    assert [e["arena_w_m"] for e in a] != [e["arena_w_m"] for e in c]
    # dropping the noise range changes no other draw
    d = generate(DatagenConfig(**{**RANGED, "noise_frac": None})).manifest["episodes"]
    keys = ("arena_w_m", "arena_h_m", "n_robots", "placement")
    assert [[e[k] for k in keys] for e in a] == [[e[k] for k in keys] for e in d]
    assert {e["noise_frac"] for e in d} == {0.01}  # the base scenario's


def test_a_grid_that_does_not_fit_becomes_random_and_says_so(monkeypatch):
    monkeypatch.setattr("syncsbc.pipeline.simulation.simulate", _fake_simulate([]))
    cfg = DatagenConfig(**{**RANGED, "robot_range": (16, 16), "arena_width_m": (1.2, 1.2), "aspect": (1.6, 1.6),
                           "placement": "grid", "controllers": ["D1"], "seeds": [0]})
    ep = generate(cfg).manifest["episodes"][0]
    assert ep["placement"] == "random" and "grid does not fit" in ep["placement_note"]
    assert draw_condition(cfg, 0, None, 0, "D1", 0).placement == "grid"


def test_without_ranges_the_episodes_are_the_base_scenarios(monkeypatch):
    calls = []
    monkeypatch.setattr("syncsbc.pipeline.simulation.simulate", _fake_simulate(calls))
    ds = generate(DatagenConfig(controllers=["D1"], seeds=[0], robots=[3], duration_s=30, min_start_s=5))
    sc = calls[0]
    assert (sc.arena.width_m, sc.arena.height_m, sc.robots.placement.kind) == (1.71, 1.42, "grid")
    assert ds.manifest["conditions"] == {"robots": [3, 3], "arena_w_m": [1.71, 1.71], "arena_h_m": [1.42, 1.42],
                                         "aspect": [1.71 / 1.42] * 2, "placement": ["grid"],
                                         "noise_frac": [0.01, 0.01]}


@pytest.mark.parametrize("field,value", [("arena_width_m", (2.0, 1.0)), ("aspect", (0.0, 1.0)),
                                         ("noise_frac", (-0.1, 0.1)), ("robot_range", (0, 4)),
                                         ("placement", "hexagonal")])
def test_bad_ranges_are_user_errors(field, value):
    with pytest.raises(UserError):
        DatagenConfig(**{**RANGED, field: value})


def _cli(args, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(args)
    out = capsys.readouterr()
    return exit_.value.code, out.out, out.err


def test_datagen_ranges_then_train_writes_the_card_the_warning_reads(tmp_path, capsys):
    data = tmp_path / "dg"
    code, out, err = _cli(["datagen", str(data), "--controllers", "D1,A1", "--seeds", "0", "--robots", "3:4",
                           "--arena-width", "1.5:1.9", "--aspect", "1:1.2", "--placement", "random",
                           "--noise", "0.01:0.02", "--duration", "25", "--min-start", "5",
                           "--unconverged", "keep"], capsys)
    assert code == 0, err
    m = json.loads((data / "manifest.json").read_text())
    cond = m["conditions"]
    assert 3 <= cond["robots"][0] <= cond["robots"][1] <= 4 and 1.5 <= cond["arena_w_m"][0] <= 1.9
    assert cond["placement"] == ["random"] and m["datagen"]["arena_width_m"] == [1.5, 1.9]
    model = tmp_path / "m.safetensors"
    code, out, err = _cli(["train", str(data), "--width", "8", "--window", "40", "--stride", "20", "--epochs", "1",
                           "--out", str(model)], capsys)
    assert code == 0, err
    card = json.loads((tmp_path / "m.json").read_text())
    assert card["trained_on"]["conditions"] == cond and card["trained_on"]["datagen"] == m["datagen"]
    r = training_ranges(str(model))
    assert r.robots == tuple(cond["robots"]) and r.arena_w_m == tuple(cond["arena_w_m"]) and r.window == (40, 40)
    esi = syncsbc.load_scenario("scenarios/examples/syncsbc-esi.yaml", overrides=[
        f"classifier.model={model}", "classifier.window=40", "robots.count=3",
        f"arena.width_m={cond['arena_w_m'][0]}", f"arena.height_m={cond['arena_h_m'][0]}"])
    assert check_scenario(esi)[1] == []
    far = esi.model_copy(update={"arena": esi.arena.model_copy(update={"width_m": 2.6})})
    assert [p.split(" (")[0] for p in check_scenario(far)[1]] == [f"arena 2.6 x {cond['arena_h_m'][0]:.3g} m"]
    code, _, err = _cli(["datagen", str(tmp_path / "x"), "--robots", "4:x"], capsys)
    assert code == 2 and "LOW:HIGH" in err


def test_evaluate_groups_by_a_recorded_condition(tmp_path, monkeypatch, capsys):
    from syncsbc.learn.checkpoint import make_header, save_checkpoint
    from syncsbc.learn.dataset import save_dataset
    from syncsbc.learn.models import build_model

    monkeypatch.setattr("syncsbc.pipeline.simulation.simulate", _fake_simulate([]))
    data = save_dataset(generate(DatagenConfig(**{**RANGED, "duration_s": 60})), tmp_path / "ds")
    import torch

    torch.manual_seed(0)
    m = build_model("tcn", width=8).eval()
    h = make_header(m, window=10, stride=5, sample_rate_hz=10.0, mean_m=1.0, std_m=0.6, training={})
    model = str(save_checkpoint(tmp_path / "m.safetensors", m, h))
    code, out, err = _cli(["evaluate", model, str(data), "--split", "all", "--group-by", "n_robots",
                           "--json", str(tmp_path / "e.json")], capsys)
    assert code == 0, err
    body = json.loads((tmp_path / "e.json").read_text())
    sizes = sorted({e["n_robots"] for e in json.loads((data / "manifest.json").read_text())["episodes"]})
    assert [g["n_robots"] for g in body["groups"]] == sizes  # numeric order
    assert sum(g["windows"] for g in body["groups"]) == body["windows"]
    correct = sum(g["accuracy"] * g["windows"] for g in body["groups"])
    assert correct == pytest.approx(body["accuracy"] * body["windows"])
    code, _, err = _cli(["evaluate", model, str(data), "--group-by", "colour"], capsys)
    assert code == 2 and "no stream record has the key 'colour'" in err
