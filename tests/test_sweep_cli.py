"""``syncsbc sweep``: reruns skip finished runs, bad input leaves the store untouched, and a SIGKILL loses
at most the runs in flight."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from syncsbc.cli import main
from syncsbc.experiments import executors
from syncsbc.experiments.store import read_records
from syncsbc.experiments.sweep import load_sweep

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "scenarios" / "examples" / "dispersal-d1.yaml"
TINY = f"scenario: {BASE}\nset: {{duration_s: 2}}\ngrid: {{robots.count: [2, 3]}}\nseeds: 2\nmetrics: [robots, t_gt_s]\n"


def sweep(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["sweep", *map(str, args), "--quiet"])
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


def snapshot(directory: Path) -> dict[str, bytes]:
    return {str(p.relative_to(directory)): p.read_bytes() for p in sorted(directory.rglob("*")) if p.is_file()}


def test_sweep_writes_every_run_once_and_a_rerun_skips_them(tmp_path, capsys):
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY)
    out = tmp_path / "store"
    assert sweep([path, "--out", out, "--keep-runs"], capsys)[0] == 0
    records = read_records(out / "results.jsonl")
    specs = load_sweep(path).specs
    assert sorted(r["id"] for r in records) == sorted(s.id for s in specs)
    rows = (out / "summary.csv").read_text().splitlines()
    assert rows[0] == "id,seed,robots.count,wall_time_s,robots,t_gt_s" and len(rows) == 5
    assert [row.split(",")[0] for row in rows[1:]] == [s.id for s in specs]  # sweep order
    assert rows[1].split(",")[4] == "2"
    kept = json.loads((out / "runs" / specs[0].id / "summary.json").read_text())
    assert kept == records[[r["id"] for r in records].index(specs[0].id)]["summary"]
    meta = json.loads((out / "sweep.json").read_text())
    assert [r["id"] for r in meta["runs"]] == [s.id for s in specs]

    before = (out / "results.jsonl").read_bytes()
    assert sweep([path, "--out", out], capsys)[0] == 0
    assert (out / "results.jsonl").read_bytes() == before  # nothing ran again
    path.write_text(TINY.replace("seeds: 2", "seeds: 3"))
    code, _, _ = sweep([path, "--out", out], capsys)
    assert code == 0 and len(read_records(out / "results.jsonl")) == 6  # only the new seed's runs
    code, stdout, _ = sweep([path, "--out", out, "--dry-run"], capsys)
    assert code == 0 and "6 runs, 6 finished, 0 to run" in stdout


@pytest.mark.parametrize("body, fragment", [
    (TINY.replace("robots.count", "robots.cout"), "robots.cout: unknown key"),
    (TINY.replace("{robots.count: [2, 3]}", "{}"), "empty grid"),
    (TINY.replace("[2, 3]", "[2, -3]"), "robots.count=-3"),
])
def test_bad_sweeps_exit_2_with_one_line_and_leave_the_store_untouched(tmp_path, capsys, body, fragment):
    good = tmp_path / "good.yaml"
    good.write_text(TINY)
    out = tmp_path / "store"
    assert sweep([good, "--out", out], capsys)[0] == 0
    before = snapshot(out)
    bad = tmp_path / "bad.yaml"
    bad.write_text(body)
    code, _, err = sweep([bad, "--out", out], capsys)
    assert code == 2 and fragment in err and err.count("\n") == 1 and "Traceback" not in err
    assert snapshot(out) == before
    code, _, err = sweep([bad, "--out", tmp_path / "fresh"], capsys)
    assert code == 2 and not (tmp_path / "fresh").exists()


def test_unreachable_dask_scheduler_exits_2_before_the_store_is_touched(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(executors, "CONNECT_TIMEOUT_S", 1.0)
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY)
    code, _, err = sweep([path, "--out", tmp_path / "store", "--dask", "tcp://127.0.0.1:9"], capsys)
    assert code == 2 and "cannot reach the Dask scheduler at tcp://127.0.0.1:9" in err
    assert not (tmp_path / "store").exists()
    code, _, err = sweep([path, "--out", tmp_path / "store", "--dask", "127.0.0.1:9"], capsys)
    assert code == 2 and "not a scheduler address" in err and not (tmp_path / "store").exists()
    code, _, err = sweep([path, "--out", tmp_path / "store", "--workers", "0"], capsys)
    assert code == 2 and "--workers" in err and not (tmp_path / "store").exists()


def test_a_failing_run_is_reported_and_retried_not_stored(tmp_path, capsys, monkeypatch):
    from syncsbc.experiments import sweep as sweep_module

    real = sweep_module.run_spec

    def flaky(spec):
        if spec.params["robots.count"] == 3:
            return {"id": spec.id, "error": "RuntimeError: boom", "traceback": "..."}
        return real(spec)

    monkeypatch.setattr(sweep_module, "run_spec", flaky)
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY)
    code, _, err = sweep([path, "--out", tmp_path / "st"], capsys)
    assert code == 1 and "2 run(s) raised" in err and "boom" in err
    assert len(read_records(tmp_path / "st" / "results.jsonl")) == 2
    assert len((tmp_path / "st" / "failures.jsonl").read_text().splitlines()) == 2
    monkeypatch.setattr(sweep_module, "run_spec", real)
    assert sweep([path, "--out", tmp_path / "st"], capsys)[0] == 0
    assert len(read_records(tmp_path / "st" / "results.jsonl")) == 4


def test_sigkill_mid_sweep_loses_only_runs_in_flight_and_a_rerun_completes_it(tmp_path):
    path = tmp_path / "kill.yaml"
    path.write_text(f"scenario: {BASE}\nset: {{duration_s: 25, robots.count: 4}}\n"
                    "grid: {behavior.schedule.0.controller: [D1, D2, D3, A1, C1]}\nseeds: 4\n")
    out = tmp_path / "store"
    cmd = [sys.executable, "-m", "syncsbc", "sweep", str(path), "--out", str(out), "--workers", "2", "--quiet"]
    proc = subprocess.Popen(cmd, cwd=tmp_path, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    results = out / "results.jsonl"
    deadline = time.monotonic() + 90
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if results.exists() and results.read_bytes().count(b"\n") >= 4:
                break
            time.sleep(0.02)
        assert proc.poll() is None, f"the sweep ended before it could be killed: {proc.stderr.read().decode()}"
        os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its worker processes, no chance to clean up
    finally:
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    survived = read_records(results)
    total = len(load_sweep(path).specs)
    assert 4 <= len(survived) < total
    assert len({r["id"] for r in survived}) == len(survived)

    rerun = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert rerun.returncode == 0, rerun.stderr
    raw = results.read_bytes()
    assert raw.endswith(b"\n")
    lines = [json.loads(line) for line in raw.splitlines()]  # every line parses
    ids = [r["id"] for r in lines]
    assert sorted(ids) == sorted(s.id for s in load_sweep(path).specs)  # every run exactly once
    assert [r["id"] for r in lines[: len(survived)]] == [r["id"] for r in survived]  # kept, not redone
    assert len((out / "summary.csv").read_text().splitlines()) == total + 1
