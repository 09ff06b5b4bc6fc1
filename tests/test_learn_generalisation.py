"""The generalisation benchmark (`syncsbc evaluate MODEL --conditions FILE`): each held-out condition's
episodes are simulated with its overrides and scored per condition against its target; the shipped
conditions file lists the issue's conditions; the table is written as CSV or JSON."""

import csv
import json
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from syncsbc.cli import main
from syncsbc.core.classes import CLASSES
from syncsbc.errors import UserError
from syncsbc.learn.checkpoint import make_header, save_checkpoint
from syncsbc.learn.dataset import window_starts
from syncsbc.learn.models import build_model
from syncsbc.pipeline.generalisation import load_conditions, run_condition, shipped_path

torch.set_num_threads(1)
LEVEL = {"aggregation": 0.2, "cyclic_pursuit": 1.0, "dispersal": 1.8}  # metres, per behavior


def _windows(samples: int, window: int = 20, stride: int = 10) -> int:
    """Windows of one held-out stream: the whole stream, not split."""
    return len(window_starts(samples, window, stride))


def _fake_simulate(sc):
    """Robots read a constant per behavior at 10 Hz; in arenas wider than 2 m aggregation reads as dispersal."""
    from syncsbc.core.controllers import KNOWN_CONTROLLERS

    ref = sc.behavior.schedule[0].controller
    behavior = KNOWN_CONTROLLERS[ref].behavior if isinstance(ref, str) else ref.behavior
    level = LEVEL["dispersal" if behavior == "aggregation" and sc.arena.width_m > 2 else behavior]
    t = np.arange(0, sc.duration_s, 0.1)
    return SimpleNamespace(tof=[(t, np.full(len(t), level)) for _ in range(sc.robots.count)],
                           segments=[SimpleNamespace(t_gt_s=1.0)])


class _Threshold:
    """A stand-in classifier: the class whose level is nearest the window's mean."""

    window, stride, sample_rate_hz = 20, 10, 10.0

    def predict_proba(self, x):
        levels = np.array([LEVEL[c] for c in CLASSES])
        return np.eye(3, dtype=np.float32)[np.abs(x.mean(axis=1)[:, None] - levels).argmin(axis=1)]


FILE = """
defaults: {seeds: [5], duration_s: 12, min_start_s: 2, stride: 10, set: [sensor.rate_hz=10], robots: [2]}
conditions:
  - {name: lab, target: 0.97}
  - {name: wide, set: [arena.width_m=2.2, arena.height_m=1.8]}
  - {name: variants, variants: 1, variant_scale: 0.05, variants_only: true, controllers: [D1, A1]}
"""


@pytest.fixture
def conditions(tmp_path, monkeypatch):
    monkeypatch.setattr("syncsbc.pipeline.simulation.simulate", _fake_simulate)
    path = tmp_path / "c.yaml"
    path.write_text(FILE)
    return path


def test_each_condition_runs_with_its_overrides_and_is_judged_against_its_target(conditions):
    held = load_conditions(conditions)
    assert [h.name for h in held] == ["lab", "wide", "variants"] and held[0].target == 0.97
    lab, wide, var = (run_condition(_Threshold(), h) for h in held)
    per_stream = _windows((12 - 2) * 10)
    assert (lab.episodes, lab.kept, lab.windows) == (9, 9, 9 * 2 * per_stream)
    assert lab.accuracy == 1.0 and lab.met and lab.verdict() == "met"
    assert wide.accuracy == pytest.approx(2 / 3) and wide.verdict() == f"short by {0.95 - 2 / 3:.4f}"
    assert wide.confusion[0] == [0, 0, wide.windows // 3]  # aggregation read as dispersal
    assert (var.episodes, var.windows) == (4, 2 * 2 * per_stream)  # only the variants' streams are scored
    assert run_condition(_Threshold(), held[0], seeds=[1, 2], controllers=["C1"]).episodes == 2


@pytest.mark.parametrize("text,why", [
    ("conditions: []", "non-empty list"),
    ("conditions: [{name: a, robot: [5]}]", "unknown key"),
    ("conditions: [{name: a}, {name: a}]", "twice"),
    ("conditions: [{set: [a=1]}]", "name"),
    ("defaults: {seeds: [1]}\nextra: 1\nconditions: [{name: a}]", "top-level"),
])
def test_bad_conditions_files_are_one_line_errors(tmp_path, text, why):
    (tmp_path / "c.yaml").write_text(text)
    with pytest.raises(UserError, match=why):
        load_conditions(tmp_path / "c.yaml")
    with pytest.raises(UserError, match="not found"):
        load_conditions(tmp_path / "none.yaml")


def test_the_shipped_file_lists_the_issues_conditions():
    held = {h.name: h for h in load_conditions(shipped_path())}
    assert len(held) == 10 and held["paper arena 1.71 x 1.42 m"].target == 0.97
    assert all(h.target == 0.95 for n, h in held.items() if not n.startswith("paper"))
    assert held["arena 2.2 x 1.8 m"].overrides == ["arena.width_m=2.2", "arena.height_m=1.8"]
    assert held["16 robots (arena scaled)"].datagen["robots"] == [16]
    assert held["+-20% variants"].variants_only and held["+-20% variants"].datagen["variant_scale"] == 0.2
    assert min(held["paper arena 1.71 x 1.42 m"].datagen["seeds"]) >= 100  # never the training seeds 0-2


def _cli(args, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(args)
    out = capsys.readouterr()
    return exit_.value.code, out.out, out.err


def test_cli_prints_the_table_and_writes_csv_and_json(conditions, tmp_path, capsys):
    torch.manual_seed(0)
    m = build_model("tcn", width=8).eval()
    h = make_header(m, window=20, stride=10, sample_rate_hz=10.0, mean_m=1.0, std_m=0.6, training={})
    model = str(save_checkpoint(tmp_path / "m.safetensors", m, h))
    code, out, err = _cli(["evaluate", model, "--conditions", str(conditions), "--only", "lab,wide",
                           "--out", str(tmp_path / "t.csv")], capsys)
    assert code == 0, err
    assert "lab" in out and "wide" in out and "conditions meet their target" in out
    rows = list(csv.DictReader(open(tmp_path / "t.csv")))
    assert [r["condition"] for r in rows] == ["lab", "wide"] and rows[0]["target"] == "0.97"
    code, _, err = _cli(["evaluate", model, "--conditions", str(conditions), "--only", "variants", "--seeds", "6",
                         "--duration", "10", "--out", str(tmp_path / "t.json")], capsys)
    assert code == 0, err
    body = json.loads((tmp_path / "t.json").read_text())
    row = body["conditions"][0]
    assert row["condition"] == "variants" and row["windows"] == 2 * 2 * _windows(80) and body["seeds"] == [6]
    assert row["met"] == (row["accuracy"] >= 0.95) and sum(map(sum, row["confusion"])) == row["windows"]
    for args, why in ((["--only", "nope"], "no condition"), (["--split", "all"], "give no DATA"),
                      ([str(tmp_path)], "give no DATA")):
        code, _, err = _cli(["evaluate", model, "--conditions", str(conditions), *args], capsys)
        assert code == 2 and why in err and err.strip().count("\n") == 0
    code, _, err = _cli(["evaluate", model], capsys)
    assert code == 2 and "--conditions" in err


def test_episodes_cache_simulates_each_condition_once(conditions, tmp_path, monkeypatch):
    held = load_conditions(conditions)
    calls = []
    monkeypatch.setattr("syncsbc.pipeline.simulation.simulate", lambda sc: calls.append(1) or _fake_simulate(sc))
    cache = tmp_path / "cache"
    first = [run_condition(_Threshold(), h, cache_dir=cache) for h in held[:2]]
    simulated = len(calls)
    assert simulated == 18 and len(list(cache.iterdir())) == 2      # one dataset per condition
    again = [run_condition(_Threshold(), h, cache_dir=cache) for h in held[:2]]
    assert len(calls) == simulated                                  # nothing simulated again
    assert [(r.windows, r.accuracy, r.confusion) for r in again] == [(r.windows, r.accuracy, r.confusion) for r in first]
    run_condition(_Threshold(), held[0], seeds=[7], cache_dir=cache)   # other episodes: simulated, a new entry
    assert len(calls) == simulated + 9 and len(list(cache.iterdir())) == 3
