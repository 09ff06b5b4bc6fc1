"""Lockstep sweeps (``--lockstep K``): runs differing only in seed, stepped together in one process, give the
records and run directories of the same runs executed alone."""

import sys
from dataclasses import replace
from pathlib import Path

import pytest

from syncsbc.cli import main
from syncsbc.errors import UserError
from syncsbc.experiments.executors import make_executor
from syncsbc.experiments.lockstep import group_key, lockstep_groups, run_group
from syncsbc.experiments.store import read_records
from syncsbc.experiments.sweep import SweepFile, deterministic, expand, load_sweep, run_spec, run_sweep

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "fixtures"))
from rundir_identity import fingerprint_file  # noqa: E402

EXAMPLES = ROOT / "scenarios" / "examples"


def specs_of(scenario: str, seeds, **settings):
    sweep = SweepFile.model_validate({"scenario": scenario, "set": settings, "seeds": seeds})
    return expand(sweep, EXAMPLES)


def comparable(record: dict) -> dict:
    out = {k: v for k, v in record.items() if k != "wall_time_s"}
    out["summary"] = deterministic(record["summary"])
    return out


def fingerprints(directory: Path) -> dict[str, str]:
    return {p.name: fingerprint_file(p) for p in sorted(directory.iterdir()) if p.is_file()}


def test_groups_hold_only_runs_that_differ_in_seed_in_sweep_order():
    sweep = SweepFile.model_validate({"scenario": "dispersal-d1.yaml", "set": {"duration_s": 1},
                                      "grid": {"robots.count": [2, 3]}, "seeds": 5})
    specs = expand(sweep, EXAMPLES)  # count 2: seeds 0..4, then count 3: seeds 0..4
    groups = lockstep_groups(specs, 2)
    assert [[s.seed for s in g] for g in groups] == [[0, 1], [2, 3], [4], [0, 1], [2, 3], [4]]
    assert [{s.params["robots.count"] for s in g} for g in groups] == [{2}] * 3 + [{3}] * 3
    assert [s for g in groups for s in g] == specs
    assert len(lockstep_groups(specs, 8)) == 2
    assert group_key(specs[0]) == group_key(specs[4]) != group_key(specs[5])
    kept = replace(specs[1], keep_dir="/tmp/x")  # writing a run directory or not is part of the group
    assert group_key(kept) != group_key(specs[0])
    with pytest.raises(ValueError):
        lockstep_groups(specs, 0)


def test_lockstep_records_and_run_directories_equal_runs_alone(tmp_path):
    # crashes, a partition, latency and loss: many timers and ties on the one SimPy heap of each run
    specs = specs_of("partition.yaml", 2, duration_s=32, **{"classifier.model": "oracle"})
    alone = [run_spec(replace(s, keep_dir=str(tmp_path / "alone" / s.id))) for s in specs]
    together = run_group([replace(s, keep_dir=str(tmp_path / "lockstep" / s.id)) for s in specs])
    assert [comparable(r) for r in together] == [comparable(r) for r in alone]
    assert [comparable(r) for r in run_group(specs, ticks=7)] == [comparable(r) for r in alone]
    assert alone[0]["summary"]["messages"] != alone[1]["summary"]["messages"]  # the seeds do differ
    for spec in specs:
        want = fingerprints(tmp_path / "alone" / spec.id)
        assert "beliefs.csv" in want and "messages.csv" in want
        assert fingerprints(tmp_path / "lockstep" / spec.id) == want


def test_lockstep_with_the_bundled_tcn_equals_runs_alone():
    # the TCN's first window is due after 600 samples (27.3 s at 22 Hz)
    specs = specs_of("syncsbc-esi.yaml", [0, 3], duration_s=29, **{"robots.count": 3})
    alone = [run_spec(s) for s in specs]
    assert [comparable(r) for r in run_group(specs)] == [comparable(r) for r in alone]
    assert all(r["summary"]["messages"]["sent"] > 0 for r in alone)


def test_a_run_that_raises_leaves_the_rest_of_its_group_running():
    specs = specs_of("syncsbc-esi.yaml", 3, duration_s=4, **{"classifier.model": "oracle"})
    broken = replace(specs[1], scenario=dict(specs[1].scenario, duration_s="soon"))
    records = run_group([specs[0], broken, specs[2]])
    assert "error" in records[1] and records[1]["id"] == broken.id and "duration_s" in records[1]["error"]
    assert [comparable(records[i]) for i in (0, 2)] == [comparable(run_spec(specs[i])) for i in (0, 2)]


def test_run_sweep_with_lockstep_stores_the_same_records(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(f"scenario: {EXAMPLES / 'esb-oracle-aggregation.yaml'}\nset: {{duration_s: 6}}\n"
                    "grid: {network.loss.p: [0.0, 0.2]}\nseeds: 3\n")
    sweep = load_sweep(path)
    with make_executor(1) as ex:
        plain = run_sweep(sweep, tmp_path / "plain", ex)
        locked = run_sweep(sweep, tmp_path / "locked", ex, lockstep=2)
    assert plain.ran == locked.ran == 6 and not locked.failures
    by_id = {r["id"]: comparable(r) for r in read_records(tmp_path / "plain" / "results.jsonl")}
    got = {r["id"]: comparable(r) for r in read_records(tmp_path / "locked" / "results.jsonl")}
    assert got == by_id
    with pytest.raises(UserError):
        run_sweep(sweep, tmp_path / "bad", make_executor(1), lockstep=-1)
    assert not (tmp_path / "bad").exists()


def test_cli_lockstep_option(tmp_path, capsys):
    path = tmp_path / "s.yaml"
    path.write_text(f"scenario: {EXAMPLES / 'dispersal-d1.yaml'}\nset: {{duration_s: 2}}\nseeds: 3\n")
    with pytest.raises(SystemExit) as exc:
        main(["sweep", str(path), "--out", str(tmp_path / "store"), "--lockstep", "2", "--quiet"])
    assert exc.value.code == 0
    assert len(read_records(tmp_path / "store" / "results.jsonl")) == 3
    with pytest.raises(SystemExit) as exc:
        main(["sweep", str(path), "--out", str(tmp_path / "other"), "--lockstep", "-1", "--quiet"])
    assert exc.value.code == 2 and "--lockstep" in capsys.readouterr().err
    assert not (tmp_path / "other").exists()


def test_a_group_whose_worker_is_always_lost_fails_its_runs_only(tmp_path, monkeypatch):
    from syncsbc.experiments import lockstep
    from syncsbc.experiments.executors import MAX_ATTEMPTS, WorkerLost

    path = tmp_path / "s.yaml"
    path.write_text(f"scenario: {EXAMPLES / 'dispersal-d1.yaml'}\nset: {{duration_s: 1}}\nseeds: 5\n")
    sweep = load_sweep(path)
    real, calls = lockstep.run_group, []

    def killer(group, ticks=1):
        calls.append([s.seed for s in group])
        if any(s.seed == 2 for s in group):
            raise WorkerLost("killed")
        return real(group, ticks)

    monkeypatch.setattr(lockstep, "run_group", killer)
    with make_executor(1) as ex:
        outcome = run_sweep(sweep, tmp_path / "store", ex, lockstep=2)
    assert calls.count([2, 3]) == MAX_ATTEMPTS and [0, 1] in calls and [4] in calls
    assert sorted(f["id"] for f in outcome.failures) == sorted(s.id for s in sweep.specs if s.seed in (2, 3))
    assert all("worker lost" in f["error"] for f in outcome.failures)
    assert sorted(r["seed"] for r in read_records(tmp_path / "store" / "results.jsonl")) == [0, 1, 4]
