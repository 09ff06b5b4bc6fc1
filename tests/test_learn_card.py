"""Out-of-distribution warning: a scenario outside the classifier's training ranges (arena, swarm size,
window) is named in one line by `syncsbc run` before the run and recorded in summary.json."""

import json
from pathlib import Path

import torch

import syncsbc
from syncsbc.cli import main
from syncsbc.learn.card import check_scenario, out_of_distribution, ranges_from_datagen, training_ranges
from syncsbc.learn.checkpoint import make_header, save_checkpoint
from syncsbc.learn.models import build_model

ROOT = Path(__file__).resolve().parents[1]
ESI = ROOT / "scenarios/examples/syncsbc-esi.yaml"


def _sc(*sets):
    return syncsbc.load_scenario(ESI, overrides=list(sets))


def test_the_bundled_card_ranges_and_what_lies_outside():
    r = training_ranges("builtin")
    assert r.robots == (4, 16) and r.window == (600, 600)
    assert r.arena_w_m[0] < 1.4 and 2.5 < r.arena_w_m[1] < 2.6 and r.arena_h_m[0] < 1.0 and r.arena_h_m[1] > 2.0
    assert check_scenario(_sc())[1] == []
    assert check_scenario(_sc("arena.width_m=2.2", "arena.height_m=1.8"))[1] == []   # trained on such arenas
    assert check_scenario(_sc("robots.count=5"))[1] == []
    assert check_scenario(_sc("arena.width_m=3.5", "arena.height_m=1.8"))[1] == [
        f"arena 3.5 x 1.8 m (trained on {r.arena_w_m[0]:g}-{r.arena_w_m[1]:g} x {r.arena_h_m[0]:g}-{r.arena_h_m[1]:g} m)"]
    assert check_scenario(_sc("robots.count=20", "robots.placement={kind: random}"))[1] == ["20 robots (trained on 4-16)"]
    big = check_scenario(_sc("robots.count=100", "arena.scale_with_robots=true"))[1]
    assert len(big) == 2 and big[1] == "100 robots (trained on 4-16)"
    assert check_scenario(_sc("robots.count=20", "robots.placement={kind: random}", "classifier.model=oracle")) == (None, [])
    assert check_scenario(_sc("robots.count=20", "robots.placement={kind: random}", "protocol.stack=none")) == (None, [])


def test_ranges_of_a_datagen_record_and_of_a_checkpoint_without_card(tmp_path):
    r = ranges_from_datagen({"robots": [5, 16], "window": 300, "scenario": None,
                             "overrides": ["arena.scale_with_robots=true"]}, "x")
    assert r.robots == (5, 16) and r.window == (300, 300)
    assert r.arena_w_m[0] < 1.71 < r.arena_w_m[1]
    assert out_of_distribution(_sc("robots.count=12", "arena.scale_with_robots=true"), r, window=300) == []
    assert out_of_distribution(_sc("robots.count=6"), r, window=600) == [
        "window 600 samples (trained on 300)"]
    torch.manual_seed(0)
    m = build_model("tcn", width=8).eval()
    h = make_header(m, window=30, stride=5, sample_rate_hz=22.0, mean_m=0.7, std_m=0.3,
                    training={"dataset_info": {"robots": [4, 6]}})
    path = save_checkpoint(tmp_path / "m.safetensors", m, h)
    r = training_ranges(str(path), h)
    assert r.robots == (4, 6) and r.window == (30, 30) and r.arena_w_m is None
    assert check_scenario(_sc(f"classifier.model={path}"))[1] == ["8 robots (trained on 4-6)"]
    (tmp_path / "m.json").write_text(json.dumps({"trained_on": {"datagen": {"robots": [8], "window": 30}}}))
    assert check_scenario(_sc(f"classifier.model={path}"))[1] == []  # the card beside it wins


def _run(*args):
    try:
        main(["run", str(ESI), "--quiet", "--set", "duration_s=1", *args])
    except SystemExit as exc:
        assert exc.code in (0, None)


def test_run_warns_in_one_line_and_summary_records_it(tmp_path, capsys):
    _run("--out", str(tmp_path / "r"), "--set", "robots.count=20", "--set", "robots.placement={kind: random}")
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if "training conditions" in ln]
    assert len(lines) == 1 and "20 robots (trained on 4-16)" in lines[0] and lines[0].startswith("warning:")
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert summary["out_of_distribution"] == ["20 robots (trained on 4-16)"]
    assert set(summary["wall_s"]) == {"startup_s", "loop_s", "end_s"}
    _run("--out", str(tmp_path / "q"))
    assert "training conditions" not in capsys.readouterr().err
    assert "out_of_distribution" not in json.loads((tmp_path / "q" / "summary.json").read_text())
