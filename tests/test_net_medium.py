"""The medium feature by feature: range modes, asymmetric ranges, occlusion, faults, capacity, graphs."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
import simpy

from syncsbc.core.rng import RandomStreams
from syncsbc.net.journal import MessageJournal
from syncsbc.net.medium import Medium
from syncsbc.net.occlusion import arena_walls
from syncsbc.net.scripted import Beacon, run_scripted
from syncsbc.scenario.faults import FaultsConfig
from syncsbc.scenario.network import NetworkConfig


def net(**kw) -> NetworkConfig:
    return NetworkConfig.model_validate(kw)


def faults(**kw) -> FaultsConfig:
    return FaultsConfig.model_validate(kw)


def outcomes(run, mid=None):
    """{(msg_id, receiver): 'deliver' | reason} of original copies."""
    return {
        (m, j): ("deliver" if ev == "deliver" else reason)
        for _, ev, m, _, _, j, _, _, reason, dup in run.journal.rows()
        if ev != "send" and not dup and (mid is None or m == mid)
    }


LINE = [[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]]


# --------------------------------------------------------------------------- range


def test_send_mode_reaches_exactly_the_robots_within_radius():
    run = run_scripted(net(radius_m=0.6), LINE, [(0.0, 0), (0.0, 1)], duration_s=1)
    assert outcomes(run) == {(0, 1): "deliver", (1, 0): "deliver", (1, 2): "deliver"}


def test_the_boundary_is_inclusive():
    run = run_scripted(net(radius_m=0.5), LINE, [(0.0, 0)], duration_s=1)
    assert outcomes(run) == {(0, 1): "deliver"}


def test_both_mode_drops_a_receiver_that_left_during_flight():
    cfg = net(radius_m=0.6, range_check="both", latency={"delay_s": 1.0})
    run = run_scripted(cfg, lambda t: np.array([[0.0, 0.0], [0.5 + t, 0.0], [0.3, 0.0]]), [(0.0, 0)], duration_s=3)
    assert outcomes(run) == {(0, 1): "out_of_range", (0, 2): "deliver"}


def test_delivery_mode_reaches_a_robot_that_arrived_and_forgets_one_that_left():
    cfg = net(radius_m=0.6, range_check="delivery", delivery_margin_m=0.1, latency={"delay_s": 1.0})
    moving = lambda t: np.array([[0.0, 0.0], [0.65 - 0.1 * t, 0.0], [0.5 + t, 0.0]])  # noqa: E731
    run = run_scripted(cfg, moving, [(0.0, 0)], duration_s=3)
    assert outcomes(run) == {(0, 1): "deliver"}  # robot 2 was never a receiver: no row at all


def test_delivery_mode_defers_send_time_verdicts_to_delivery():
    cfg = net(radius_m=0.6, range_check="delivery", latency={"delay_s": 1.0}, loss={"p": 1.0})
    run = run_scripted(cfg, lambda t: np.array([[0.0, 0.0], [0.3, 0.0], [0.5 + t, 0.0]]), [(0.0, 0)], duration_s=3)
    rows = [r for r in run.journal.rows() if r[1] != "send"]
    assert [(r[0], r[5], r[8]) for r in rows] == [(1.0, 1, "loss")]


def test_per_robot_ranges_make_links_asymmetric():
    cfg = net(radius_m=0.6, ranges=[{"robots": [0], "radius_m": 1.2}])
    run = run_scripted(cfg, LINE, [(0.0, 0), (0.0, 2)], duration_s=1)
    assert outcomes(run) == {(0, 1): "deliver", (0, 2): "deliver", (1, 1): "deliver"}


# --------------------------------------------------------------------------- occlusion


def test_a_robot_between_two_others_blocks_the_link():
    cfg = net(radius_m=2.0, occlusion={"robots": True})
    run = run_scripted(cfg, LINE, [(0.0, 0)], duration_s=1, body_radius_m=0.058)
    assert outcomes(run) == {(0, 1): "deliver", (0, 2): "occluded"}
    side = [[0.0, 0.0], [0.5, 0.2], [1.0, 0.0]]  # 0.2 m off the line: clear
    assert outcomes(run_scripted(cfg, side, [(0.0, 0)], duration_s=1)) == {(0, 1): "deliver", (0, 2): "deliver"}


def test_an_obstacle_wall_blocks_links_that_cross_it_and_arena_walls_never_do():
    cfg = net(radius_m=2.0, occlusion={"walls": True})
    wall = [((0.75, -1.0), (0.75, 1.0))]
    run = run_scripted(cfg, LINE, [(0.0, 0)], duration_s=1, obstacles=wall)
    assert outcomes(run) == {(0, 1): "deliver", (0, 2): "occluded"}
    inside = [[0.2, 0.2], [0.9, 0.4], [1.5, 1.2]]
    run = run_scripted(cfg, inside, [(0.0, 0)], duration_s=1, obstacles=arena_walls(1.71, 1.42))
    assert outcomes(run) == {(0, 1): "deliver", (0, 2): "deliver"}


# --------------------------------------------------------------------------- faults


def test_blackout_silences_sender_and_receiver_only_inside_its_window():
    f = faults(blackouts=[{"robots": [1], "start_s": 1.0, "duration_s": 1.0}])
    sends = [(0.5, 1), (1.5, 1), (1.5, 0), (2.5, 0)]
    run = run_scripted(net(radius_m=0.6), LINE, sends, duration_s=5, faults=f)
    got = outcomes(run)
    mid = {v: k for k, v in run.sent.items()}  # (time, sender) -> message id
    assert got[(mid[0.5, 1], 0)] == got[(mid[0.5, 1], 2)] == "deliver"
    assert got[(mid[1.5, 1], 0)] == got[(mid[1.5, 1], 2)] == "blackout"  # robot 1 cannot send
    assert got[(mid[1.5, 0], 1)] == "blackout"  # nor receive
    assert got[(mid[2.5, 0], 1)] == "deliver"  # window over


def test_blackout_is_judged_at_delivery_for_the_receiver():
    f = faults(blackouts=[{"robots": [1], "start_s": 0.5, "duration_s": 1.0}])
    cfg = net(radius_m=0.6, latency={"delay_s": 1.0})
    run = run_scripted(cfg, LINE, [(0.0, 0), (1.0, 0)], duration_s=5, faults=f)
    assert outcomes(run) == {(0, 1): "blackout", (1, 1): "deliver"}


def test_one_way_partition_blocks_only_from_earlier_to_later_groups():
    f = faults(partitions=[{"groups": [[0]], "direction": "one_way"}])
    run = run_scripted(net(radius_m=5.0), LINE, [(0.0, 0), (0.0, 1)], duration_s=1, faults=f)
    assert outcomes(run) == {(0, 1): "partition", (0, 2): "partition", (1, 0): "deliver", (1, 2): "deliver"}


def test_overlapping_partitions_add_their_cuts():
    f = faults(partitions=[{"groups": [[0, 1]]}, {"groups": [[1, 2]], "start_s": 0.0}])
    run = run_scripted(net(radius_m=5.0), [[0, 0], [0.1, 0], [0.2, 0], [0.3, 0]], [(0.0, 1)], duration_s=1, faults=f)
    assert outcomes(run) == {(0, 0): "partition", (0, 2): "partition", (0, 3): "partition"}


def test_isolate_random_picks_the_same_robot_for_the_same_seed():
    f = faults(isolate=[{"robot": "random", "start_s": 0.0}])
    picks = set()
    for seed in (3, 3, 4, 5, 6, 7):
        run = run_scripted(net(radius_m=5.0), LINE, [(0.0, r) for r in range(3)], duration_s=1, faults=f, seed=seed)
        cut = {(m, j) for (m, j), o in outcomes(run).items() if o == "partition"}
        isolated = {r for r in range(3) if all(((r, j) in cut) for j in range(3) if j != r)}
        assert len(isolated) == 1
        picks.add((seed, isolated.pop()))
    assert len({p for s, p in picks if s == 3}) == 1


def test_a_crashed_receiver_gets_nothing_and_a_crashed_sender_sends_nothing():
    f = faults(crashes=[{"robot": 1, "at_s": 1.0, "restart_after_s": 1.0}])
    cfg = net(radius_m=0.6, latency={"delay_s": 0.2})
    run = run_scripted(cfg, LINE, [(0.5, 0), (0.9, 0), (1.5, 0), (2.5, 0), (1.5, 1)], duration_s=5, faults=f)
    got = outcomes(run)
    assert got[(0, 1)] == "deliver"  # before the crash
    assert got[(1, 1)] == "crashed"  # arrives at 1.1 s, robot down
    assert got[(2, 1)] == "crashed"
    assert got[(3, 1)] == "deliver"  # restarted at 2 s
    assert not any(s == 1 for s, _ in [(run.sent[m][1], m) for m in run.sent if 1.0 <= run.sent[m][0] < 2.0])


def test_a_crash_loses_what_was_still_waiting_in_the_transmit_queue():
    env = simpy.Environment()
    journal = MessageJournal()
    cfg = net(radius_m=1.0, capacity={"bitrate_bps": 1000})  # a 16-byte beacon is on air 0.128 s
    m = Medium(env, cfg, FaultsConfig(), RandomStreams(0), 2, lambda: np.array(LINE[:2]), lambda r, x: None, journal)
    for k in range(3):
        m.broadcast(0, Beacon(sender=0, seq=k))
    env.run(0.2)  # the first is through; the second is on air, the third waits
    m.set_crashed(0, True)
    env.run(2.0)
    got = {(mid, ev, reason) for _, ev, mid, *_, reason, _ in journal.rows() if ev != "send"}
    assert got == {(0, "deliver", None), (1, "drop", "crashed"), (2, "drop", "crashed")}


# --------------------------------------------------------------------------- capacity


def test_bitrate_adds_airtime_and_queueing_to_latency():
    cfg = net(radius_m=1.0, latency={"delay_s": 0.0}, capacity={"bitrate_bps": 1000})
    run = run_scripted(cfg, LINE[:2], [(0.0, 0), (0.0, 0), (0.0, 0)], duration_s=2)
    lat = [r[7] for r in run.journal.rows() if r[1] == "deliver"]
    assert lat == pytest.approx([0.128, 0.256, 0.384])


def test_a_full_queue_drops_whole_messages():
    cfg = net(radius_m=1.0, capacity={"bitrate_bps": 1000, "queue_limit": 1})
    run = run_scripted(cfg, LINE, [(0.0, 1)] * 4, duration_s=2)
    got = outcomes(run)
    assert [got[(m, 0)] for m in range(4)] == ["deliver", "deliver", "queue_full", "queue_full"]
    assert got[(2, 2)] == "queue_full"


def test_overlapping_receptions_collide_and_separated_ones_do_not():
    cfg = net(radius_m=1.0, capacity={"bitrate_bps": 1000, "collisions": True})
    run = run_scripted(cfg, LINE, [(0.0, 0), (0.05, 2)], duration_s=2)  # both on air at robot 1
    got = outcomes(run)
    assert got[(0, 1)] == got[(1, 1)] == "collision"
    run = run_scripted(cfg, LINE, [(0.0, 0), (0.2, 2)], duration_s=2)
    assert set(outcomes(run).values()) == {"deliver"}


# --------------------------------------------------------------------------- timing


def test_latency_per_transmission_reaches_all_receivers_at_once_and_per_copy_does_not():
    pos = np.random.default_rng(0).uniform(0, 0.4, (6, 2))
    one = net(latency={"model": "exponential", "mean_s": 0.1, "per": "transmission"})
    times = {t for t, _, _ in run_scripted(one, pos, [(0.0, 0)], duration_s=5).deliveries}
    assert len(times) == 1
    each = net(latency={"model": "exponential", "mean_s": 0.1, "per": "copy"})
    times = {t for t, _, _ in run_scripted(each, pos, [(0.0, 0)], duration_s=5).deliveries}
    assert len(times) == 5


def test_per_link_latency_has_a_fixed_base_per_link():
    cfg = net(latency={"model": "per_link", "base_low_s": 0.01, "base_high_s": 0.05, "jitter_mean_s": 0.0})
    pos = np.random.default_rng(0).uniform(0, 0.4, (4, 2))
    run = run_scripted(cfg, pos, [(0.1 * k, k % 4) for k in range(40)], duration_s=10)
    per_link: dict = {}
    for _, ev, _, _, s, j, _, lat, _, _ in run.journal.rows():
        if ev == "deliver":
            per_link.setdefault((s, j), set()).add(round(lat, 12))
    assert all(len(v) == 1 for v in per_link.values())
    assert len({next(iter(v)) for v in per_link.values()}) == len(per_link)  # links differ


def test_kernel_callbacks_may_broadcast_from_inside_a_delivery():
    env = simpy.Environment()
    journal = MessageJournal()
    got = []
    medium: Medium

    def deliver(r, msg):
        got.append((env.now, r, msg.seq))
        if msg.seq < 3:
            medium.broadcast(r, Beacon(sender=r, seq=msg.seq + 1))

    cfg = net(radius_m=0.6, latency={"delay_s": 0.1})
    medium = Medium(env, cfg, FaultsConfig(), RandomStreams(0), 2, lambda: np.array(LINE[:2]), deliver, journal)
    medium.broadcast(0, Beacon(sender=0, seq=0))
    env.run(5)
    assert got == [(0.1, 1, 0), (0.2, 0, 1), (pytest.approx(0.3), 1, 2), (pytest.approx(0.4), 0, 3)]


# --------------------------------------------------------------------------- graphs


def test_graph_is_the_radius_graph_with_fault_attributes():
    pos = np.random.default_rng(2).uniform(0, 2, (12, 2))
    f = faults(partitions=[{"groups": [[0, 1, 2]], "start_s": 1.0}], blackouts=[{"robots": [5], "start_s": 0.0}])
    run = run_scripted(net(radius_m=0.7), pos, [], duration_s=0.5, faults=f)
    g = run.medium.graph()
    expect = {(i, j) for i in range(12) for j in range(i + 1, 12) if np.sum((pos[i] - pos[j]) ** 2) <= 0.49}
    assert {tuple(sorted(e)) for e in g.edges} == expect
    assert g.nodes[5]["radio_off"] and not g.nodes[4]["radio_off"]
    assert not any(c for _, _, c in g.edges(data="cut"))
    later = run.medium.graph(now=1.5)
    assert all(c == ((i < 3) != (j < 3)) for i, j, c in later.edges(data="cut"))
    assert np.allclose(g.nodes[3]["pos"], pos[3])


def test_hearing_graph_follows_asymmetric_ranges_and_drops_silent_robots():
    cfg = net(radius_m=0.6, ranges=[{"robots": [0], "radius_m": 1.2}])
    run = run_scripted(cfg, LINE, [], duration_s=0.1)
    h = run.medium.hearing()
    assert set(h.edges) == {(0, 1), (1, 0), (1, 2), (2, 1), (0, 2)}
    run.medium.set_crashed(1, True)
    assert set(run.medium.hearing().edges) == {(0, 2)}
    assert isinstance(run.medium.graph(), nx.Graph)


@pytest.mark.parametrize("per", ["transmission", "copy"])
def test_fired_arrival_events_are_reused_not_accumulated(per):
    """Memory stays bounded by the copies in flight at once, however long the run."""
    cfg = net(radius_m=1.0, latency={"model": "uniform", "low_s": 0.0, "high_s": 0.02, "per": per}, duplicate_p=0.2)
    run = run_scripted(cfg, LINE, [(0.01 * k, k % 3) for k in range(3000)], duration_s=40)
    assert len(run.deliveries) > 5000
    assert len(run.medium._pool) <= 3 * 2 * 3  # at most ~3 messages in flight, 2 copies each, duplicates
