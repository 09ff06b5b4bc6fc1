"""The fault timeline: crash events, random choices, clocks and link states."""

from __future__ import annotations

import math

import pytest

from syncsbc.core.rng import RandomStreams
from syncsbc.net.faults import CrashEvent, FaultTimeline
from syncsbc.scenario.faults import FaultsConfig


def timeline(n=8, seed=0, **kw):
    return FaultTimeline(FaultsConfig.model_validate(kw), n, RandomStreams(seed))


def test_crash_events_in_time_order_with_restart_before_crash_at_one_instant():
    t = timeline(crashes=[
        {"robot": 2, "at_s": 5.0, "restart_after_s": 5.0, "keep_state": True},
        {"robot": 2, "at_s": 10.0},
        {"robot": 1, "at_s": 1.0, "restart_after_s": 2.0},
    ])
    assert t.crash_events == [
        CrashEvent(1.0, 1, True, False),
        CrashEvent(3.0, 1, False, False),
        CrashEvent(5.0, 2, True, True),
        CrashEvent(10.0, 2, False, True),
        CrashEvent(10.0, 2, True, False),
    ]
    assert t.crashed(2, 7.0) and not t.crashed(2, 4.9) and t.crashed(2, 1e9) and not t.crashed(1, 3.0)


def test_random_crashes_pick_free_robots_reproducibly():
    spec = {"crashes": [{"robot": "random", "at_s": 1.0, "restart_after_s": 1.0} for _ in range(3)] + [{"robot": 0, "at_s": 0.5}]}
    a = timeline(n=4, seed=7, **spec).downtimes
    assert a == timeline(n=4, seed=7, **spec).downtimes
    robots = [r for r, *_ in a]
    assert sorted(robots) == [0, 1, 2, 3]  # 0 is down, so the three random ones take 1, 2, 3
    seeds = {tuple(r for r, *_ in timeline(n=8, seed=s, crashes=spec["crashes"][:1]).downtimes) for s in range(10)}
    assert len(seeds) > 1


def test_clocks_local_and_global_are_inverse_and_drift_scales_delays():
    t = timeline(clocks={"robots": [{"robot": 3, "offset_s": 0.25, "drift_ppm": 200}]})
    assert t.local_time(3, 10.0) == pytest.approx(0.25 + 10.0 * (1 + 200e-6))
    assert t.global_time(3, t.local_time(3, 12.5)) == pytest.approx(12.5)
    assert t.global_delay(3, 1.0) == pytest.approx(1 / (1 + 200e-6))
    assert t.local_time(0, 4.0) == 4.0 and t.global_delay(0, 2.0) == 2.0


def test_random_clocks_are_seeded_per_robot_and_explicit_ones_win():
    spec = {"clocks": {"offset_std_s": 0.1, "drift_std_ppm": 50, "robots": [{"robot": 1, "offset_s": 0.0}]}}
    a, b = timeline(seed=1, **spec), timeline(seed=1, **spec)
    assert list(a.offset_s) == list(b.offset_s) and a.offset_s[1] == 0.0 and a.drift_ppm[1] == 0.0
    assert len(set(a.offset_s.tolist())) == 8
    n16 = timeline(n=16, seed=1, **spec)
    assert list(n16.offset_s[:8]) == list(a.offset_s)  # adding robots shifts nobody's clock


def test_link_state_is_piecewise_constant_over_fault_boundaries():
    t = timeline(
        partitions=[{"groups": [[0, 1]], "start_s": 2.0, "duration_s": 3.0}],
        blackouts=[{"robots": [4], "start_s": 4.0}],
    )
    assert t.boundaries == [2.0, 4.0, 5.0]
    s = t.link_state(3.0)
    assert (s.start_s, s.end_s) == (2.0, 4.0) and s.cuts and not s.radio_off
    assert t.cut(0, 2, 3.0) and not t.cut(0, 1, 3.0) and not t.cut(0, 2, 5.0)
    assert t.radio_off(4, 4.0) and t.radio_off(4, 1e6) and not t.radio_off(4, 3.99)
    last = t.link_state(7.0)
    assert last.end_s == math.inf and not last.cuts
    assert t.link_state(0.0).quiet and not t.link_state(4.5).quiet


def test_isolate_is_a_partition_of_one():
    t = timeline(isolate=[{"robot": 5, "start_s": 1.0, "direction": "one_way"}])
    assert t.cut(5, 0, 1.0) and not t.cut(0, 5, 1.0) and not t.cut(0, 1, 1.0)
