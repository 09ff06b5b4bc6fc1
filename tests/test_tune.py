"""``syncsbc tune``: the belief-timing objective, a tiny study that writes an includable override file,
and bad input (storage URL, tune file) that exits 2 before anything is written."""

import json
from pathlib import Path

import pytest

from syncsbc import load_scenario
from syncsbc.cli import main
from syncsbc.errors import UserError
from syncsbc.experiments.tune import DEFAULT_SPACES, belief_cost, load_tune
from syncsbc.measure.summary import Summary

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "scenarios" / "examples" / "dispersal-d1.yaml"
# D1 converges (t_GT about 9.3 s under the shipped bands, established 5 s later) and, with a 40-sample
# window, beliefs form within 16 s.
TINY = (f"name: tiny\nscenario: {BASE}\n"
        "set: {classifier.model: oracle, classifier.window: 40, classifier.stride: 10, protocol.smoothing.ramp_steps: 0,"
        " duration_s: 16}\nstrategies: [sample_hold]\ntrials: 3\n")


def tune(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["tune", *map(str, args), "--quiet"])
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


def segment(t_gt, delays, t_end=20.0):
    return {"t_gt_s": t_gt, "t_end": t_end, "formation_delay_s": delays}


def test_belief_cost_charges_late_early_and_missing_beliefs():
    summary = {"sync": {"segments": [segment(5.0, [1.0, -2.0, None]), {"t_gt_s": None, "concluded": 0}]}}
    cost = belief_cost(Summary.from_json(summary), early_weight=3.0, miss_penalty_s=4.0)
    assert cost.robots == 3 and cost.segments == 1
    assert cost.total == pytest.approx(1.0 + 3.0 * 2.0 + (20.0 - 5.0) + 4.0)
    assert (cost.late, cost.early, cost.missed, cost.late_s) == (1, 1, 1, 1.0)
    assert cost.attrs()["early_fraction"] == pytest.approx(1 / 3)
    assert belief_cost(Summary.from_json({"sync": segment(2.0, [0.5])}), 1.0, 0.0).total == 0.5  # a one-segment block
    assert belief_cost(Summary.from_json({"t_gt_s": 3.0}), 1.0, 0.0).robots == 0  # physics only: nothing to score


def test_tiny_study_writes_a_loadable_override_and_a_rerun_continues(tmp_path, capsys):
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY)
    out = tmp_path / "tune"
    code, _, err = tune([path, "--out", out, "--workers", "2"], capsys)
    assert code == 0, err
    best = out / "best-sample_hold.yaml"
    assert "include: [best-sample_hold.yaml]" in best.read_text()
    summary = json.loads((out / "tune.json").read_text())["strategies"]["sample_hold"]
    assert summary["finished"] == 3 and summary["best_value"] >= 0
    assert set(summary["best_params"]) == set(DEFAULT_SPACES["sample_hold"])

    scenario_file = tmp_path / "use.yaml"
    scenario_file.write_text(f"include: [tune/best-sample_hold.yaml]\nprotocol: {{stack: esb}}\n")
    scenario = load_scenario(scenario_file)
    assert scenario.protocol.stack == "esb"  # the including file wins
    for name, value in summary["best_params"].items():  # component.parameter, as under protocol:
        component, _, parameter = name.partition(".")
        assert getattr(getattr(scenario.protocol, component), parameter) == value

    code, _, err = tune([path, "--out", out, "--trials", "4"], capsys)
    assert code == 0, err
    import optuna

    storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(out / "study.journal")))
    study = optuna.load_study(study_name="tiny-sample_hold", storage=storage)
    assert len(study.trials) == 4 and all(t.state.name == "COMPLETE" for t in study.trials)
    assert study.best_value == json.loads((out / "tune.json").read_text())["strategies"]["sample_hold"]["best_value"]

    # the result table (not --quiet; nothing left to run) names the best parameters, whole, though piped
    with pytest.raises(SystemExit) as exc:
        main(["tune", str(path), "--out", str(out), "--trials", "4"])
    assert exc.value.code == 0
    table = capsys.readouterr().out
    best_params = json.loads((out / "tune.json").read_text())["strategies"]["sample_hold"]["best_params"]
    for name in best_params:
        assert name in table
    assert "…" not in table and max(len(line) for line in table.splitlines()) > 80


@pytest.mark.parametrize("url, fragment", [
    ("sqlite:////nonexistent-dir/sub/x.db", "cannot open sqlite:////nonexistent-dir/sub/x.db"),
    ("no-such-dialect://x", "cannot open no-such-dialect://x"),
    ("just-a-name", "not a database URL"),
])
def test_bad_storage_url_exits_2_and_writes_nothing(tmp_path, capsys, url, fragment):
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY)
    code, _, err = tune([path, "--out", tmp_path / "tune", "--storage", url], capsys)
    assert code == 2 and fragment in err and err.count("\n") == 1
    assert not (tmp_path / "tune").exists()


@pytest.mark.parametrize("extra, fragment", [
    ("space: {sample_hold: {belief.taux: [0.1, 0.2]}}\n", "space.sample_hold.belief.taux: not a parameter of stack sample_hold"),
    ("space: {sample_hold: {tau: [0.1, 0.2]}}\n", "valid: consensus.step_s"),
    ("space: {sample_hold: {gossip.quiet_s: [0.1, 0.2]}}\n", "not a parameter of stack sample_hold"),
    ("space: {sample_hold: {belief.tau: [0.9, 0.1]}}\n", "low <= high"),
    ("space: {sample_hold: {smoothing.alpha_end: [0.1, 2.0]}}\n", "space.sample_hold.smoothing.alpha_end = 2.0"),
    ("space: {averaging: {belief.on: [0.5, 0.9]}}\n", "not among the strategies"),
])
def test_bad_tune_files_are_user_errors(tmp_path, extra, fragment):
    path = tmp_path / "t.yaml"
    path.write_text(TINY + extra)
    with pytest.raises(UserError) as exc:
        load_tune(path)
    assert fragment in str(exc.value) and "\n" not in str(exc.value)


def test_tune_file_may_not_set_what_it_tunes(tmp_path):
    path = tmp_path / "t.yaml"
    path.write_text(TINY.replace("duration_s: 16}", "duration_s: 16, protocol.stack: esb}"))
    with pytest.raises(UserError, match="protocol.stack: chosen by 'strategies'"):
        load_tune(path)
    path.write_text(TINY.replace("duration_s: 16}", "duration_s: 16, protocol.belief.tau: 0.5}"))
    with pytest.raises(UserError, match="protocol.belief.tau: tuned"):
        load_tune(path)
    path.write_text(TINY.replace("duration_s: 16}", "duration_s: 16, protocol.belief: {tau: 0.5}}"))
    with pytest.raises(UserError, match="protocol.belief.tau: tuned"):
        load_tune(path)
    path.write_text(TINY)
    with pytest.raises(UserError, match="unknown strategy 'nope'"):
        load_tune(path, strategies=["nope"])


def test_a_study_whose_runs_never_reach_t_gt_exits_2(tmp_path, capsys):
    path = tmp_path / "short.yaml"
    path.write_text(TINY.replace("duration_s: 16", "duration_s: 3"))
    code, _, err = tune([path, "--out", tmp_path / "tune"], capsys)
    assert code == 2 and "t_GT" in err


def test_an_rdb_storage_url_holds_the_study_instead_of_the_journal(tmp_path, capsys):
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY)
    url = f"sqlite:///{tmp_path / 'studies.db'}"
    code, _, err = tune([path, "--out", tmp_path / "tune", "--storage", url, "--trials", "1"], capsys)
    assert code == 0, err
    assert json.loads((tmp_path / "tune" / "tune.json").read_text())["storage"] == url
    assert not (tmp_path / "tune" / "study.journal").exists() and (tmp_path / "studies.db").stat().st_size > 0
    assert (tmp_path / "tune" / "best-sample_hold.yaml").exists()


def test_a_trial_left_running_by_a_killed_tune_is_failed_and_not_counted(tmp_path, capsys):
    import optuna
    from optuna.storages.journal import JournalFileBackend

    path = tmp_path / "tiny.yaml"
    path.write_text(TINY)
    (tmp_path / "tune").mkdir()
    storage = optuna.storages.JournalStorage(JournalFileBackend(str(tmp_path / "tune" / "study.journal")))
    optuna.create_study(storage=storage, study_name="tiny-sample_hold").ask()  # never told: what a kill leaves
    code, _, err = tune([path, "--out", tmp_path / "tune", "--trials", "2"], capsys)
    assert code == 0, err
    states = [t.state.name for t in optuna.load_study(study_name="tiny-sample_hold", storage=storage).trials]
    assert states == ["FAIL", "COMPLETE", "COMPLETE"]


def test_a_tune_of_the_authors_rules_searches_their_parameters(tmp_path):
    """With protocol.rules: authors in ``set`` the space names the authors' variant's parameters; ours
    does not have them. The shipped tune file of the authors' rules loads."""
    space = "strategies: [averaging]\nspace: {averaging: {belief.ep: [0.05, 0.95], belief.hyst: [1, 10]}}\n"
    tiny = TINY.replace("strategies: [sample_hold]\n", "").replace(" protocol.smoothing.ramp_steps: 0,", "")
    path = tmp_path / "t.yaml"
    path.write_text(tiny.replace("duration_s: 16}", "duration_s: 16, protocol.rules: authors}") + space)
    loaded = load_tune(path)
    assert [p.name for p in loaded.spaces["averaging"]] == ["belief.ep", "belief.hyst"]
    assert all(s.scenario["protocol"]["rules"] == "authors" for s in loaded.specs["averaging"])
    path.write_text(tiny + space)
    with pytest.raises(UserError, match="belief.ep: not a parameter of stack averaging"):
        load_tune(path)
    shipped = load_tune(ROOT / "scenarios" / "sweeps" / "tune-stage1-authors.yaml")
    assert set(shipped.spaces) == {"sample_hold", "averaging", "entropy", "variance"}
