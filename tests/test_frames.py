"""Results as DataFrames (a run directory, the in-memory result, a sweep store, Parquet) and --out/--force."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import syncsbc
from syncsbc.report.frames import sweep_frame, write_parquet

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """An 8 s ESB run on the oracle (messages and beliefs), in memory and written."""
    scenario = syncsbc.load_scenario(ROOT / "scenarios/examples/esb-oracle-aggregation.yaml", overrides=["duration_s=8"])
    result = syncsbc.simulate(scenario)
    out = result.write(tmp_path_factory.mktemp("run") / "esb")
    return result, out


def test_run_dir_frames_have_units_and_one_time_column(short_run):
    _, out = short_run
    run = syncsbc.RunDir(out)
    for name in ("metrics", "robots", "messages", "beliefs"):
        frame = getattr(run.frames, name)
        assert isinstance(frame, pd.DataFrame) and frame.columns[0] == "time_s", name
    robots = run.frames.robots
    assert list(robots.columns) == ["time_s", "robot", "x_m", "y_m", "theta_rad", "v_mps", "omega_radps", "tof_m", "detected"]
    assert str(robots["robot"].dtype) == "Int64" and len(robots) == 8 * 81
    messages = run.frames.messages
    assert "t_s" not in messages.columns and {"sender", "receiver", "latency_s", "reason"} <= set(messages.columns)
    sends = messages[messages["event"] == "send"]
    assert sends["receiver"].isna().all() and str(messages["receiver"].dtype) == "Int64"
    summary = json.loads((out / "summary.json").read_text())
    assert len(sends) == summary["messages"]["sent"]


def test_in_memory_frames_equal_the_files(short_run):
    result, out = short_run
    run = syncsbc.RunDir(out)
    for name in ("metrics", "robots", "messages", "beliefs"):
        mem, disk = getattr(result.frames, name), getattr(run.frames, name)
        assert list(mem.columns) == list(disk.columns), name
        assert len(mem) == len(disk), name
        for col in mem.columns:
            a, b = mem[col], disk[col]
            if a.dtype.kind == "f" or b.dtype.kind == "f":
                np.testing.assert_allclose(a.astype(float), b.astype(float), atol=1e-4, err_msg=f"{name}.{col}")
            else:
                assert a.astype(str).tolist() == b.astype(str).tolist(), f"{name}.{col}"
    # the journal's own times: exact
    np.testing.assert_array_equal(result.frames.messages["time_s"], run.frames.messages["time_s"])


def test_parquet_tables_load_the_same(short_run, tmp_path):
    _, out = short_run
    import shutil

    copy = Path(shutil.copytree(out, tmp_path / "pq"))
    written = write_parquet(copy)
    assert {p.name for p in written} == {"metrics.parquet", "robots.parquet", "messages.parquet", "beliefs.parquet"}
    a, b = syncsbc.RunDir(out).frames.messages, syncsbc.RunDir(copy).frames.messages
    pd.testing.assert_frame_equal(a, b, check_dtype=False)


def test_sweep_store_is_one_frame_of_runs(tmp_path):
    store = tmp_path / "store"
    store.mkdir()
    records = [
        {"id": "a", "seed": 0, "params": {"network.loss.p": 0.0}, "wall_time_s": 1.0,
         "summary": {"t_gt_s": 9.5, "sync": {"delta_s": 1.25}, "messages": {"sent": 10}}},
        {"id": "b", "seed": 0, "params": {"network.loss.p": 0.3}, "wall_time_s": 1.1,
         "summary": {"t_gt_s": None, "sync": {"delta_s": None}, "messages": {"sent": 14}}},
    ]
    text = "".join(json.dumps(r) + "\n" for r in records) + '{"id": "cut sho'  # a killed writer's tail
    (store / "results.jsonl").write_text(text)
    frame = sweep_frame(store)
    assert frame["id"].tolist() == ["a", "b"]
    assert frame["network.loss.p"].tolist() == [0.0, 0.3]
    assert frame["sync.delta_s"].dtype.kind == "f" and np.isnan(frame["sync.delta_s"][1])
    assert frame.groupby("network.loss.p")["messages.sent"].mean().tolist() == [10, 14]


def cli(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "syncsbc", *args], cwd=cwd, capture_output=True, text=True)


def test_out_into_a_non_empty_directory_needs_force(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "messages.csv").write_text("stale\n")
    (out / "notes.txt").write_text("mine\n")
    proc = cli("run", "scenarios/examples/esb-oracle-aggregation.yaml", "--set", "duration_s=2", "--out", str(out), "-q")
    assert proc.returncode == 2 and "not empty" in proc.stderr and "--force" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and not (out / "summary.json").exists()  # refused before running
    proc = cli("run", "scenarios/examples/aggregation-a1.yaml", "--set", "duration_s=2", "--out", str(out), "-q", "--force")
    assert proc.returncode == 0, proc.stderr
    assert not (out / "messages.csv").exists()  # a physics-only run writes none: the stale one is gone
    assert (out / "notes.txt").read_text() == "mine\n" and (out / "robots.csv").is_file()


def test_version():
    proc = cli("--version")
    assert proc.returncode == 0 and proc.stdout.strip() == f"syncsbc {syncsbc.__version__}"
