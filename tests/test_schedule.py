"""Behavior schedules: timed switches, switches on the synchronized belief, overrides."""

from __future__ import annotations

from dataclasses import astuple

import numpy as np

from syncsbc.core.controllers import KNOWN_CONTROLLERS
from syncsbc.scenario import scenario_from_dict
from syncsbc.sim.controllers import known_controller
from syncsbc.sim.schedule import BehaviorSchedule


def _schedule(behavior: dict, n: int = 4) -> BehaviorSchedule:
    return BehaviorSchedule(scenario_from_dict({"behavior": behavior, "robots": {"count": n}}).behavior, n)


def test_known_table_labels():
    labels = {k: c.behavior for k, c in KNOWN_CONTROLLERS.items()}
    assert [k for k, b in labels.items() if b == "cyclic_pursuit"] == ["C1", "C2", "C3"]
    assert [k for k, b in labels.items() if b == "dispersal"] == ["D1", "D2", "D3"]
    assert [k for k, b in labels.items() if b == "aggregation"] == ["A1", "A2", "A3"]
    assert known_controller(" a1") is known_controller("A1")
    assert all(astuple(known_controller(k)) == astuple(p) for k, p in KNOWN_CONTROLLERS.items())


def test_binary_command_picks_by_detection():
    c = known_controller("C1")
    v, w = c.command(np.array([True, False]))
    assert list(v) == [c.v_t_mps, c.v_f_mps] and list(w) == [c.omega_t_radps, c.omega_f_radps]


def test_timed_switch_moves_everyone_at_once():
    s = _schedule({"schedule": [{"controller": "C1", "until": {"time_s": 10}}, {"controller": "A1"}]})
    assert s.advance(9.99) == []
    moved = s.advance(10.0)
    assert sorted(m.robot for m in moved) == [0, 1, 2, 3]
    assert all(m.time_s == 10.0 for m in moved)
    assert all(c.name == "A1" for c in s.controllers(10.0))


def test_on_sync_switch_is_per_robot_and_needs_the_right_behavior():
    s = _schedule(
        {
            "schedule": [
                {"controller": "C1", "until": {"on_sync": "own", "delay_s": 0.5}},
                {"controller": "A1", "until": {"on_sync": "aggregation"}},
                {"controller": "D1"},
            ]
        }
    )
    s.on_sync_belief(2, "dispersal", 1.0)  # wrong behavior: nothing armed
    assert s.advance(5.0) == []
    s.on_sync_belief(2, "cyclic_pursuit", 5.0)
    assert s.advance(5.4) == []
    (m,) = s.advance(5.5)
    assert (m.robot, m.step, m.time_s) == (2, 1, 5.5)
    assert [c.name for c in s.controllers(6.0)] == ["C1", "C1", "A1", "C1"]
    s.on_sync_belief(2, "aggregation", 7.0)
    (m,) = s.advance(7.0)
    assert (m.robot, m.step) == (2, 2)
    s.on_sync_belief(2, "dispersal", 8.0)  # last step: nothing further
    assert s.advance(100.0) == []


def test_overrides_halt_and_replace_from_their_time():
    s = _schedule(
        {"schedule": [{"controller": "D1"}], "overrides": [{"robots": [0], "halted": True, "from_s": 2}, {"robots": [1, 3], "controller": "A2"}]}
    )
    assert [c.name for c in s.controllers(1.0)] == ["D1", "A2", "D1", "A2"]
    assert [c.name for c in s.controllers(2.0)] == ["halted", "A2", "D1", "A2"]
    v, w = s.commands(3.0, np.array([True, False]), np.array([0, 2]))
    assert (v[0], w[0]) == (0.0, 0.0)
    assert v[1] == known_controller("D1").v_f_mps
