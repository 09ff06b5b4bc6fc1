"""The simulator checked against live mode: ESB and ESI, 8 robots at 0.8 m, live over UDP and simulated.

Both runs replay the same recording (the simulated run, made first, is the live run's ``--recording``), so they see
the same predictions at the same times and the same motion; what differs is the network (real
sockets, processes and timers) and the time base. Tolerances (the issue's): the same synchronized
belief at the end, messages until convergence within 15%, Δ within 0.5 s.

Cost: the examples run 72 of their 120 s (ESI concludes near 65 s) at 2x real time (36 s of wall
time), both stacks at once, one process per robot; docs/live.md measures 1x, 2x and 3x against the
simulator. Real time would take 72 s, most of the suite's budget for live tests.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from syncsbc.live.compare import compare_runs, row_map
from syncsbc.live.record import record
from syncsbc.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
STACKS = ("esb", "esi")
DURATION_S, SCALE = 72, 2


def alive(pid: int) -> bool:
    """Whether ``pid`` is a live robot process (not a zombie, not a reused pid)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
        cmd = Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z" and b"syncsbc.live.robot" in cmd


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("agree")
    for st in STACKS:  # the simulated runs first: their CPU would otherwise delay the other stack's robots
        scenario = load_scenario(ROOT / f"scenarios/examples/{st}-oracle-aggregation.yaml", overrides=[f"duration_s={DURATION_S}"])
        record(scenario, base / f"{st}-sim")
    procs = {
        st: subprocess.Popen(
            [sys.executable, "-m", "syncsbc", "live", f"scenarios/examples/{st}-oracle-aggregation.yaml",
             "--duration", str(DURATION_S), "--time-scale", str(SCALE), "--no-check", "--json", "--out", str(base / st),
             "--recording", str(base / f"{st}-sim")],
            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env={**os.environ, "COLUMNS": "200"},
        )
        for st in STACKS
    }
    for st, p in procs.items():
        out, err = p.communicate(timeout=600)
        assert p.returncode == 0, err
    return base


@pytest.mark.parametrize("stack", STACKS)
def test_live_agrees_with_the_simulator(runs, stack):
    live, sim = runs / stack, runs / f"{stack}-sim"
    rows = row_map(compare_runs(sim, live))
    assert rows["final s"].a == rows["final s"].b == "aggregation x8"
    assert rows["concluded"].a == rows["concluded"].b == 8
    assert abs(rows["until convergence"].rel) <= 0.15, rows["until convergence"]
    assert abs(rows["delta"].diff) <= 0.5, rows["delta"]
    info = json.loads((live / "live.json").read_text())
    assert info["mode"] == "processes" and len(info["ports"]) == 8 and info["address"] == "127.0.0.1"
    assert info["datagrams"] > 0 and all(info["robots_ended"]) and not info["failures"]
    assert not [pid for pid in info["processes"]["pids"] if alive(pid)]  # every robot process is gone


def test_a_live_run_directory_reads_like_a_simulated_one(runs):
    from syncsbc import RunDir

    live, sim = RunDir(runs / "esi"), RunDir(runs / "esi-sim")
    keys_live, keys_sim = set(live.summary.to_json()), set(sim.summary.to_json())
    assert keys_live <= keys_sim and keys_sim - keys_live <= {"wall_s"}  # the simulator's own wall-time breakdown
    header = lambda p: p.read_text().splitlines()[0]  # noqa: E731
    for name in ("messages.csv", "beliefs.csv", "robots.csv", "metrics.csv"):
        assert header(runs / "esi" / name) == header(runs / "esi-sim" / name)
    for cmd in (["plot", str(runs / "esi")], ["view", str(runs / "esi")]):
        done = subprocess.run([sys.executable, "-m", "syncsbc", *cmd], cwd=ROOT, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
    assert (runs / "esi" / "metrics.png").stat().st_size > 0 and (runs / "esi" / "view.html").stat().st_size > 0
