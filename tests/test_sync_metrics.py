"""Sync metrics: Delta is non-negative, zero when all conclude together, unchanged by a common time
shift; robots that never conclude are counted, never dropped."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from syncsbc.measure.sync import authors_metrics, first_time, series_from_changes, sync_metrics

M = 3
Y = 1
beliefs = st.sampled_from([(False,) * M, (True, False, False), (False, True, False), (False, False, True)])
changes = st.lists(st.tuples(st.floats(0.0, 50.0).map(lambda t: round(t, 2)), beliefs), max_size=6)
swarms = st.lists(changes, min_size=1, max_size=8)


def metrics(b_changes, s_changes, t_gt, shift=0.0, messages=()):
    tb, b = series_from_changes([[(t + shift, v) for t, v in c] for c in b_changes], M, start_s=shift)
    ts, s = series_from_changes([[(t + shift, v) for t, v in c] for c in s_changes], M, start_s=shift)
    times = np.union1d(tb, ts)
    b = b[:, np.searchsorted(tb, times, side="right") - 1]
    s = s[:, np.searchsorted(ts, times, side="right") - 1]
    mt = [t + shift for t, _ in messages]
    return sync_metrics(
        times, b, s, t_gt + shift, Y, t_end=60.0 + shift, message_times=mt, message_kinds=[k for _, k in messages]
    )


@given(swarms, st.floats(0.0, 40.0))
def test_delta_is_non_negative_and_everyone_is_counted(s_changes, t_gt):
    m = metrics([[] for _ in s_changes], s_changes, t_gt)
    assert m.n_robots == len(s_changes)
    assert 0 <= m.concluded <= m.n_robots
    assert np.isnan(m.t_star).sum() == m.n_robots - m.concluded
    if m.concluded:
        assert m.delta_s >= 0
        assert m.delta_censored == (m.concluded < m.n_robots)
        assert np.all(m.t_star[~np.isnan(m.t_star)] >= t_gt)
    else:
        assert math.isnan(m.delta_s)


@given(st.integers(1, 8), st.floats(0.0, 30.0), st.floats(0.0, 20.0))
def test_delta_is_zero_when_all_conclude_together(n, t_gt, after):
    t = round(t_gt + after, 3)
    m = metrics([[] for _ in range(n)], [[(t, (False, True, False))] for _ in range(n)], t_gt)
    assert m.concluded == n
    assert m.delta_s == 0.0
    assert m.convergence_s == pytest.approx(max(t, t_gt))


@given(swarms, swarms, st.floats(0.0, 40.0).map(lambda x: round(x, 2)), st.floats(-20.0, 100.0).map(lambda x: round(x, 2)))
def test_metrics_unchanged_by_a_common_time_shift(b_changes, s_changes, t_gt, shift):
    n = min(len(b_changes), len(s_changes))
    b_changes, s_changes = b_changes[:n], s_changes[:n]
    messages = [(1.0, "state"), (30.0, "gossip"), (59.0, "state")]
    a = metrics(b_changes, s_changes, t_gt, messages=messages)
    z = metrics(b_changes, s_changes, t_gt, shift=shift, messages=messages)
    assert a.concluded == z.concluded
    for x, y in [(a.delta_s, z.delta_s), (a.swarm_formation_delay_s, z.swarm_formation_delay_s)]:
        assert (math.isnan(x) and math.isnan(y)) or x == pytest.approx(y, abs=1e-6)
    assert np.allclose(a.formation_delay_s, z.formation_delay_s, equal_nan=True, atol=1e-6)
    assert (a.false_positives, a.sync_false_positives, a.wrong_sync) == (z.false_positives, z.sync_false_positives, z.wrong_sync)
    assert a.messages_until_convergence == z.messages_until_convergence


def test_worked_example():
    on, other, off = (False, True, False), (True, False, False), (False,) * M
    b = [[(5.0, on)], [(12.0, on)], [(14.0, other)]]
    s = [[(8.0, on)], [(15.0, on)], [(16.0, other), (20.0, off)]]
    m = metrics(b, s, t_gt=10.0, messages=[(1.0, "state"), (9.0, "gossip"), (15.0, "state"), (30.0, "state")])
    assert list(m.t_b[:2]) == [5.0, 12.0] and math.isnan(m.t_b[2])
    assert list(m.t_star[:2]) == [10.0, 15.0]  # robot 0 already held it at t_GT
    assert m.concluded == 2 and m.delta_censored
    assert m.delta_s == pytest.approx(60.0 - 10.0)  # robot 2 never concluded: censored at t_end
    assert m.false_positives == 1 and m.sync_false_positives == 1 and m.wrong_sync == 1
    assert math.isnan(m.convergence_s) and math.isnan(m.swarm_formation_delay_s)
    assert m.messages_total == {"gossip": 1, "state": 3}
    assert m.messages_until_convergence == {"gossip": 1, "state": 3}  # not all concluded: up to t_end
    d = m.to_dict()
    assert d["convergence_s"] is None and d["t_b"][2] is None


def test_first_time_of_a_step_function():
    times = np.array([0.0, 2.0, 5.0])
    values = np.array([[0, 0], [1, 0], [0, 1]], dtype=bool)
    assert first_time(times, values, np.array([1, 0])) == 2.0
    assert first_time(times, values, np.array([1, 0]), t_min=3.0) == 3.0
    assert math.isnan(first_time(times, values, np.array([1, 0]), t_min=6.0))
    assert first_time(times, values, np.array([0, 1]), t_min=3.0) == 5.0


def _authors(s_changes, messages=(), t_start=0.0, t_end=60.0):
    times, s = series_from_changes(s_changes, M)
    return authors_metrics(times, s, Y, t_start=t_start, t_end=t_end, message_times=[t for t, _, _ in messages],
                           message_kinds=[k for _, k, _ in messages], message_senders=[r for _, _, r in messages])


ON, OFF, WRONG = (False, True, False), (False,) * M, (True, False, False)


def test_authors_rules_by_hand():
    """Robot 0 concludes at 10 s, loses it at 20 s and concludes again at 30 s: its authors' t* is 30 s
    (ours: 10 s). Robot 1 concludes at 12 s and holds. Robot 2 concludes at 40 s and drops at 50 s: it
    is dropped (ours counts it at t_end). Messages count only while the sender does not hold y*."""
    s_changes = [[(10.0, ON), (20.0, OFF), (30.0, ON)], [(12.0, ON)], [(40.0, ON), (50.0, WRONG)]]
    messages = [(5.0, "state", 0), (15.0, "state", 0), (25.0, "gossip", 0), (35.0, "gossip", 0),
                (11.0, "state", 1), (13.0, "state", 1), (45.0, "state", 2), (55.0, "gossip", 2)]
    a = _authors(s_changes, messages)
    assert a.t_star == [30.0, 12.0, None]
    assert a.concluded == 2 and a.delta_s == pytest.approx(18.0)
    assert a.messages_until_concluded == {"gossip": 2, "state": 2}  # 0 at 5 s and 25 s, 1 at 11 s, 2 at 55 s
    ours = metrics([[] for _ in s_changes], s_changes, 0.0)
    assert list(ours.t_star) == [10.0, 12.0, 40.0] and ours.delta_s == pytest.approx(30.0)


def test_authors_t_star_starts_at_the_interval_and_ignores_later_samples():
    a = _authors([[(2.0, ON)], [(8.0, ON), (70.0, OFF)]], t_start=5.0, t_end=60.0)
    assert a.t_star == [5.0, 8.0] and a.delta_s == pytest.approx(3.0)
    assert _authors([[(2.0, OFF)]]).delta_s is None and _authors([[(2.0, OFF)]]).concluded == 0


@given(swarms)
def test_authors_delta_never_exceeds_the_span_of_the_robots_it_keeps(s_changes):
    a = _authors(s_changes)
    kept = [t for t in a.t_star if t is not None]
    assert a.concluded == len(kept)
    assert (a.delta_s is None) == (not kept)
    if kept:
        assert a.delta_s == pytest.approx(max(kept) - min(kept)) and 0.0 <= a.delta_s <= 60.0
