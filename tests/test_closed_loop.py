"""Closed loop: oracle classifier -> protocol stacks -> radio -> beliefs and controller switches."""

from __future__ import annotations

import json

import numpy as np
import pytest

import syncsbc
from syncsbc.measure.summary import RobotFault

BASE = "scenarios/examples/aggregation-a1.yaml"


def _run(*overrides, seed=0):
    sc = syncsbc.load_scenario(BASE, overrides=["classifier.model=oracle", "output.tof_stream=false", *overrides], seed=seed)
    return syncsbc.simulate(sc)


@pytest.fixture(scope="module")
def esb_result():
    return _run("protocol.stack=esb", "duration_s=90")


def test_esb_synchronizes_every_robot(esb_result):
    sync = esb_result.summary.sync
    assert esb_result.summary.t_gt_s is not None
    assert sync.concluded == 8 and sync.wrong_sync == 0
    assert sync.delta_s < 1.0
    assert all(t >= esb_result.summary.t_gt_s for t in sync.t_star)


def test_run_directory_gains_messages_and_beliefs(esb_result, tmp_path):
    out = esb_result.write(tmp_path / "run")
    beliefs = (out / "beliefs.csv").read_text().splitlines()
    assert beliefs[0].startswith("time_s,robot,P_aggregation")
    assert len(beliefs) > 8 * 10
    messages = (out / "messages.csv").read_text().splitlines()
    assert messages[0].startswith("time_s,event,msg_id")
    summary = json.loads((out / "summary.json").read_text())
    sent = sum(1 for line in messages[1:] if ",send," in line)
    assert summary["messages"]["sent"] == sent > 0
    assert summary["protocol"] == "esb"


def test_pure_sh_sends_state_only_and_syncs_loosely():
    r = _run("protocol.stack=pure_sh", "duration_s=90")
    sync = r.summary.sync
    assert sync.concluded == 8
    # Without a Stage-2 layer each robot concludes on its own evidence: seconds apart.
    assert sync.delta_s > 2.0


def test_same_seed_same_journal(tmp_path):
    a = _run("protocol.stack=esi", "duration_s=40", seed=3).write(tmp_path / "a")
    b = _run("protocol.stack=esi", "duration_s=40", seed=3).write(tmp_path / "b")
    for name in ("messages.csv", "beliefs.csv", "robots.csv"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


def test_switch_on_synchronized_belief():
    r = _run(
        "protocol.stack=esb",
        "duration_s=120",
        "behavior.schedule=[{controller: A1, until: {on_sync: own}}, {controller: D1}]",
    )
    switches = r.summary.switches
    plain = r.summary.to_json()
    assert json.loads(json.dumps(plain)) == plain  # plain JSON types all the way down (a results store writes it)
    robots = sorted({s.robot for s in switches if s.step == 1})
    assert robots == list(range(8)), switches
    times = [s.time_s for s in switches if s.step == 1]
    t_star = r.summary.sync.segments[0].t_star
    # each robot switched on its own synchronized belief, at (or one tick after) its t*
    for robot in range(8):
        mine = [s.time_s for s in switches if s.step == 1 and s.robot == robot]
        assert mine and mine[0] >= t_star[robot] - 1e-9
        assert mine[0] - t_star[robot] <= r.scenario.physics.dt_s + 1e-9
    assert max(times) - min(times) < 1.0
    assert [s.controller for s in r.summary.segments] == ["A1", "D1"]


def test_crashed_robot_stops_and_is_counted():
    r = _run(
        "protocol.stack=esb",
        "duration_s=60",
        "faults={crashes: [{robot: 5, at_s: 1.0}]}",
    )
    mine = r.robots[r.robots[:, 1] == 5]
    late = mine[mine[:, 0] > 2.0]
    assert np.all(late[:, 5] == 0) and np.all(late[:, 6] == 0), "a crashed robot does not drive"
    assert np.any(mine[mine[:, 0] < 1.0][:, 5] != 0), "it drove before the crash"
    assert r.summary.robot_faults[0] == RobotFault(time_s=1.0, robot=5, event="crash")
    assert r.summary.sync.n_robots == 8


def test_lossy_run_journal_and_summary_agree(tmp_path):
    """8 robots, 20% loss, 50 ms mean latency: summary counters equal the journal's totals."""
    r = _run(
        "protocol.stack=esb",
        "duration_s=40",
        "network.loss={model: bernoulli, p: 0.2}",
        "network.latency={model: exponential, min_s: 0.0, mean_s: 0.05}",
    )
    out = r.write(tmp_path / "run")
    import csv

    rows = list(csv.DictReader((out / "messages.csv").open()))
    m = json.loads((out / "summary.json").read_text())["messages"]
    sends = [x for x in rows if x["event"] == "send"]
    delivered = [x for x in rows if x["event"] == "deliver"]
    dropped = [x for x in rows if x["event"] == "drop"]
    assert m["sent"] == len(sends) and m["delivered"] == len(delivered)
    by_reason = {}
    for x in dropped:
        by_reason[x["reason"]] = by_reason.get(x["reason"], 0) + 1
    assert {k: v for k, v in m["dropped"].items() if v} == by_reason
    assert m["bytes"]["sent"] == sum(int(x["bytes"]) for x in sends)
    lost = by_reason.get("loss", 0)
    copies = lost + len(delivered)
    assert 0.15 < lost / copies < 0.25, "loss rate near 20%"
    lat = np.array([float(x["latency_s"]) for x in delivered])
    assert lat.min() >= 0 and 0.035 < lat.mean() < 0.07
