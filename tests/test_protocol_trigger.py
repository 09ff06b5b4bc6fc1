"""Event trigger: fires iff E_i >= sigma n_i (documented edges), I changes only at triggers and then
equals P exactly, at most one trigger per step, sigma = 0 every step, monotone in sigma from a state."""

import copy

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from syncsbc.protocols import Broadcast, MessageReceived, PredictionReady, SampleHold, Started, TimerFired
from syncsbc.protocols.trigger import StateMessage, trigger_fires
from syncsbc.protocols.wire import f32
from syncsbc.testing.strategies import probability_vectors

M = 3
nonneg = st.one_of(st.just(0.0), st.floats(0.0, 10.0, allow_nan=False))
sigmas = st.one_of(st.just(0.0), st.floats(0.0, 5.0))


@given(nonneg, nonneg, sigmas, st.booleans())
def test_rule_and_its_edges(E, n, sigma, known):
    fires = trigger_fires(E, n, sigma, has_neighbours=known)
    if sigma == 0 or not known:
        assert fires
    elif n == 0:
        assert fires == (E > 0)
    else:
        assert fires == (E >= sigma * n)


@given(nonneg, nonneg, sigmas, sigmas, st.booleans())
def test_rule_is_monotone_in_sigma(E, n, s1, s2, known):
    lo, hi = sorted((s1, s2))
    if trigger_fires(E, n, hi, has_neighbours=known):
        assert trigger_fires(E, n, lo, has_neighbours=known)


def test_exact_agreement_fires_only_on_a_change():
    robot = EtcSampleHold(0, M, trigger={"sigma": 0.5}, smoothing={"init": "first"})
    p = np.array([0.5, 0.25, 0.25])  # P = p, exact in float32, so the neighbour's copy equals I exactly
    robot.handle(0.0, Started())
    robot.handle(0.1, PredictionReady(p))
    robot.handle(0.5, TimerFired("step"))  # first sample
    robot.handle(0.6, MessageReceived(StateMessage(sender=1, seq=1, state=f32(robot.view().I))))
    robot.handle(1.0, TimerFired("step"))
    assert robot.view().extra["n_i"] == 0.0 and not robot.fired  # E = 0, n_i = 0: nothing to say
    robot.handle(1.1, PredictionReady(np.array([0.4, 0.3, 0.3])))
    robot.handle(1.5, TimerFired("step"))
    assert robot.fired  # n_i = 0 and E > 0 fires


def test_a_lone_robot_fires_every_step_within_the_minimum_interval():
    robot = EtcSampleHold(0, M, trigger={"sigma": 0.5, "min_interval_s": 0.9})
    robot.handle(0.0, Started())
    robot.handle(0.1, PredictionReady(np.array([0.5, 0.25, 0.25])))
    fired = []
    for k in range(1, 7):
        robot.handle(0.5 * k, TimerFired("step"))
        fired.append(robot.fired)
    assert fired == [True, False, True, False, True, False]


# One robot (SampleHold, ETC on so that a state broadcast means a trigger) driven by random
# predictions, neighbour states and steps. The test keeps its own copy of what it sent the robot.
ops = st.one_of(
    st.tuples(st.just("p"), probability_vectors(M)),
    st.tuples(st.just("msg"), st.integers(1, 3), probability_vectors(M)),
    st.tuples(st.just("step"), st.floats(0.05, 1.0)),
)


class EtcSampleHold(SampleHold):
    ETC = True


def drive(robot, schedule, on_step):
    now = 0.0
    seq = {}
    heard: dict[int, np.ndarray] = {}
    robot.handle(now, Started())
    for op in schedule:
        if op[0] == "p":
            robot.handle(now, PredictionReady(np.array(op[1])))
        elif op[0] == "msg":
            seq[op[1]] = seq.get(op[1], 0) + 1
            message = StateMessage(sender=op[1], seq=seq[op[1]], state=f32(op[2]))
            robot.handle(now, MessageReceived(message))
            heard[op[1]] = np.array(message.state)
        else:
            now += op[1]
            before = robot.view()
            actions = robot.handle(now, TimerFired("step"))
            on_step(now, before, robot.view(), actions, heard)
    return robot


@given(st.lists(ops, max_size=50), sigmas, st.sampled_from([0.0, 0.0, 0.6, 1.5]))
def test_trigger_fires_iff_rule_and_held_state_changes_only_then(schedule, sigma, min_interval):
    robot = EtcSampleHold(0, M, trigger={"sigma": sigma, "min_interval_s": min_interval}, consensus={"neighbour_ttl_s": 1e6})
    state = {"last": None}

    def on_step(now, before, after, actions, heard):
        states = [a.message for a in actions if isinstance(a, Broadcast)]
        assert len(states) <= 1  # at most one trigger per robot per step
        fired = bool(states)
        assert fired == after.extra["fired"]
        if before.extra["has_prediction"]:
            if state["last"] is None:
                expected = True  # the first sample
            else:
                E = float((before.P - before.I) @ (before.P - before.I))
                n = sum(float((before.I - s) @ (before.I - s)) for s in heard.values())
                expected = trigger_fires(E, n, sigma, has_neighbours=bool(heard))
                if now - state["last"] < min_interval:
                    expected = False
            assert fired == expected
        else:
            assert not fired
        if fired:
            state["last"] = now
            assert np.array_equal(after.I, after.P)  # I = P exactly at a trigger
            assert np.array_equal(after.P, before.P)
        else:
            assert np.array_equal(after.I, before.I)  # I held between triggers

    drive(robot, schedule, on_step)


@given(st.lists(ops, max_size=40))
def test_sigma_zero_triggers_at_every_step(schedule):
    robot = EtcSampleHold(0, M, trigger={"sigma": 0.0})

    def on_step(now, before, after, actions, heard):
        assert after.extra["fired"] == before.extra["has_prediction"]

    drive(robot, schedule, on_step)


@given(st.lists(ops, max_size=40), st.floats(0.0, 2.0), st.floats(0.0, 1.0))
def test_from_one_state_a_trigger_at_sigma_also_fires_at_smaller_sigma(schedule, sigma, shrink):
    robot = drive(EtcSampleHold(0, M, trigger={"sigma": sigma}, consensus={"neighbour_ttl_s": 1e6}), schedule, lambda *a: None)
    smaller = copy.deepcopy(robot)
    smaller.trigger.sigma = sigma * shrink
    now = 1e3
    robot.handle(now, TimerFired("step"))
    smaller.handle(now, TimerFired("step"))
    if robot.fired:
        assert smaller.fired
