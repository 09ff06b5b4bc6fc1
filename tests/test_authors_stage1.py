"""The authors' Stage-1 rules and PureSH, step by step on hand-computed traces (stage1/*.py, predictor.py).

Values are chosen exact in float32 (0.75, 0.125, ...) so that what travels in a message is what was
sent. The smoothing is set to alpha = 1 (P = the last prediction) except in the EWMA tests.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from syncsbc.protocols import make_stack
from syncsbc.protocols.registry import STACKS
from syncsbc.protocols.authors import AUTHORS_STACKS
from syncsbc.protocols.authors.smoothing import SawtoothEwma, alpha_index
from syncsbc.protocols.authors.dropout import SplitMix64, keep_count
from syncsbc.protocols.authors.stage1 import BeliefMessage, authors_belief_single, authors_certainty, held_state_only_at_triggers
from syncsbc.protocols.base import Broadcast, InternalBeliefChanged, MessageReceived, PredictionReady, SetTimer, Started, \
    SyncBeliefChanged, TimerFired
from syncsbc.protocols.belief.variance import PredictionMessage
from syncsbc.protocols.trigger import StateMessage

M = 3
EXACT = {"smoothing": {"alpha_start": 1.0, "alpha_end": 1.0}}
T, F = True, False


def robot(stack, robot_id=0, **components):
    return make_stack({"stack": stack, "rules": "authors", **EXACT, **components}, robot_id, M)


def step(proto, now):
    before = proto.view()
    actions = proto.handle(now, TimerFired("step"))
    return before, actions


def beliefs(actions, kind=InternalBeliefChanged):
    return [a.b if kind is InternalBeliefChanged else a.s for a in actions if isinstance(a, kind)]


def sent(actions):
    return [a.message for a in actions if isinstance(a, Broadcast)]


# --------------------------------------------------------------------------- EWMA (predictor.py)


def test_alpha_ramp_restarts_every_ramp_steps_predictions():
    # ramp of 3: linspace(0.05, 0.4, 4) = 0.05, 0.1667, 0.2833, 0.4; the counter resets at the 4th prediction,
    # which reuses entry 2, then 1, 2, 2, 1, ...: 0.4 is never used.
    assert [alpha_index(k, 3) for k in range(9)] == [0, 1, 2, 2, 1, 2, 2, 1, 2]
    assert [alpha_index(k, 150) for k in (0, 149, 150, 151, 299, 300, 301)] == [0, 149, 149, 1, 149, 149, 1]
    ewma = SawtoothEwma(M, 0.05, 0.4, 3)
    values = [ewma.update(np.array([1.0, 0.0, 0.0]))[0] for _ in range(5)]
    alphas = [0.05, 0.05 + 0.35 / 3, 0.05 + 0.7 / 3, 0.05 + 0.7 / 3, 0.05 + 0.35 / 3]
    want, x = [], 0.0  # P starts at 0
    for a in alphas:
        x += a * (1.0 - x)
        want.append(x)
    assert values == pytest.approx(want, abs=1e-12)


def test_default_smoothing_is_the_authors_sawtooth():
    proto = make_stack({"stack": "sample_hold", "rules": "authors"}, 0, M)
    assert isinstance(proto.ewma, SawtoothEwma) and proto.view().P.tolist() == [0.0, 0.0, 0.0]
    for _ in range(150):
        proto.handle(0.0, PredictionReady(np.array([0.0, 1.0, 0.0])))
    assert proto.ewma.alpha() == pytest.approx(0.05 + 0.35 * 149 / 150)  # the 151st prediction: 0.3977 again
    proto.handle(0.0, PredictionReady(np.array([0.0, 1.0, 0.0])))
    assert proto.ewma.alpha() == pytest.approx(0.05 + 0.35 / 150)  # then back to 0.0523


# --------------------------------------------------------------------------- Sample-and-Hold, PureSH (Puresh.py)


@pytest.mark.parametrize("stack", ["sample_hold", "pure_sh"])
def test_sample_hold_trace(stack):
    proto = robot(stack, trigger={"sigma": 0.5}, belief={"rho": 0.4, "hyst": 1})
    start = proto.handle(0.0, Started())
    assert SetTimer("step", 0.5) in start and SetTimer("belief.publish", 0.8) in start
    proto.handle(0.2, MessageReceived(StateMessage(7, 1, (0.25, 0.5, 0.25))))
    proto.handle(0.3, PredictionReady(np.array([0.75, 0.125, 0.125])))

    # step 1: I = P (first step); n_i = ||I - I_7||^2 = 0.5^2 + 0.375^2 + 0.125^2 = 0.40625 > rho: no count;
    # E = 0 < sigma n_i: the trigger does not fire, yet I changed (the authors' first step).
    before, actions = step(proto, 0.5)
    v = proto.view()
    assert (v.extra["n_i"], v.extra["E"], v.extra["fired"], v.extra["counts"]) == (0.40625, 0.0, False, (0, 0, 0))
    assert [m.state for m in sent(actions)] == [(0.75, 0.125, 0.125)] and not beliefs(actions)
    why = held_state_only_at_triggers_of(stack)(proto, 0.5, before, v, TimerFired("step"), actions)
    assert why and "first step sets I = P" in why

    assert sent(proto.handle(0.8, TimerFired("belief.publish"))) == [BeliefMessage(0, (F, F, F))]
    proto.handle(0.9, MessageReceived(StateMessage(7, 2, (0.75, 0.125, 0.125))))

    # step 2: n_i = 0, E = 0: fires (0 >= sigma * 0); qualifies class 0.
    _, actions = step(proto, 1.0)
    assert (proto.view().extra["n_i"], proto.view().extra["fired"]) == (0.0, True)
    assert beliefs(actions) == [(T, F, F)]
    if stack == "pure_sh":
        assert beliefs(actions, SyncBeliefChanged) == [(T, F, F)]

    # step 3: the new prediction is sampled (E = 2 * 0.625^2 = 0.78125); n_i is taken BEFORE the sample
    # (0, it would be 0.78125 > rho after), so class 1 qualifies.
    proto.handle(1.2, PredictionReady(np.array([0.125, 0.75, 0.125])))
    _, actions = step(proto, 1.5)
    v = proto.view()
    assert (v.extra["n_i"], v.extra["E"], v.extra["fired"], v.extra["counts"]) == (0.0, 0.78125, True, (0, 1, 0))
    assert v.I.tolist() == [0.125, 0.75, 0.125] and beliefs(actions) == [(F, T, F)]
    assert sent(proto.handle(1.6, TimerFired("belief.publish"))) == [BeliefMessage(0, (F, T, F))]
    assert proto.view().s.tolist() == ([F, T, F] if stack == "pure_sh" else [F, F, F])


def held_state_only_at_triggers_of(stack):
    return next(f for f in AUTHORS_STACKS[stack].INVARIANTS if f.__name__ == held_state_only_at_triggers.__name__)


def test_dropout_keeps_a_random_subset_from_the_robots_own_stream():
    assert [keep_count(5, f) for f in (0.0, 0.1, 0.2, 0.4)] == [5, 4, 4, 3]  # round(4.5) = 4
    assert [keep_count(1, 0.4), keep_count(2, 0.4)] == [1, 1]

    def kept(seed, robot_id):
        proto = robot("pure_sh", robot_id, dropout={"seed": seed})
        proto.handle(0.0, Started())
        out = []
        for k in range(30):
            for j in (11, 12, 13, 14, 15):
                proto.handle(0.5 * k + 0.1, MessageReceived(StateMessage(j, k + 1, (0.5, 0.25, 0.25))))
            np.random.seed(k)  # a global RNG draw must change nothing
            step(proto, 0.5 * k + 0.5)
            out.append(proto.view().extra["kept"])
        return out

    a = kept(42, 0)
    assert a == kept(42, 0) and {len(x) for x in a} == {3, 4, 5}
    assert all(set(x) <= {11, 12, 13, 14, 15} for x in a)
    assert a != kept(42, 1) and a != kept(7, 0)
    stream = SplitMix64(0, 0)
    assert [stream.next() for _ in range(2)] == [0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4]  # SplitMix64's reference values


# --------------------------------------------------------------------------- averaging (averaging.py)


def test_averaging_trace_one_hop_mean_and_independent_counters():
    proto = robot("averaging", belief={"ep": 0.6, "off": 0.4, "hyst": 2})
    proto.handle(0.0, Started())
    proto.handle(0.1, PredictionReady(np.array([0.75, 0.125, 0.125])))
    proto.handle(0.2, MessageReceived(PredictionMessage(3, 1, (0.5, 0.5, 0.0))))
    _, actions = step(proto, 0.5)  # x = (0.625, 0.3125, 0.0625)
    assert proto.view().I.tolist() == [0.625, 0.3125, 0.0625] and proto.view().extra["counts"] == (1, 0, 0)
    assert [m.P for m in sent(actions)] == [(0.75, 0.125, 0.125)] and not beliefs(actions)
    _, actions = step(proto, 1.0)
    assert beliefs(actions) == [(T, F, F)]
    proto.handle(1.2, MessageReceived(PredictionMessage(3, 2, (0.25, 0.75, 0.0))))
    _, actions = step(proto, 1.5)  # x = (0.5, 0.4375, 0.0625): both between off and ep, counts kept
    assert proto.view().extra["counts"] == (2, 0, 0) and not beliefs(actions)
    proto.handle(1.6, PredictionReady(np.array([0.125, 0.75, 0.125])))
    _, actions = step(proto, 2.0)  # x = (0.1875, 0.75, 0.0625): class 0 resets to 0, class 1 counts up
    assert proto.view().extra["counts"] == (0, 1, 0) and beliefs(actions) == [(F, F, F)]


def test_averaging_believes_several_classes_and_reports_the_strongest():
    proto = robot("averaging", belief={"ep": 0.3, "hyst": 1})
    proto.handle(0.0, Started())
    proto.handle(0.1, PredictionReady(np.array([0.375, 0.625, 0.0])))
    before, actions = step(proto, 0.5)
    after = proto.view()
    assert after.extra["believed"] == (T, T, F) and beliefs(actions) == [(F, T, F)]
    why = authors_belief_single(proto, 0.5, before, after, TimerFired("step"), actions)
    assert "believe classes [0, 1] at once" in why and "class 1" in why
    # the node's default hy = 0 believes every class from the first step, P = 0 included
    default = make_stack({"stack": "averaging", "rules": "authors"}, 0, M)
    default.handle(0.0, Started())
    _, actions = step(default, 0.5)
    assert default.view().extra["believed"] == (T, T, T) and beliefs(actions) == [(T, F, F)]


# --------------------------------------------------------------------------- entropy (entropy.py)


def test_entropy_certainty_on_unnormalised_P():
    assert authors_certainty(np.array([1 / 3, 1 / 3, 1 / 3])) == pytest.approx(0.0, abs=1e-12)
    assert authors_certainty(np.array([0.5, 0.0, 0.0])) == pytest.approx(1 - 0.5 * math.log(2) / math.log(3), abs=1e-9)
    assert authors_certainty(np.zeros(3)) == pytest.approx(1.0, abs=1e-9)  # the floor: an empty P is "certain"


def test_entropy_trace_gate_on_own_P_and_no_counter():
    proto = robot("entropy")
    proto.handle(0.0, Started())
    proto.handle(0.1, PredictionReady(np.array([0.6, 0.3, 0.1])))
    _, actions = step(proto, 0.5)  # alone: argmax 0, own P 0.6 > 0.5: believed at once
    assert beliefs(actions) == [(T, F, F)] and proto.view().I.tolist() == pytest.approx([0.6, 0.3, 0.1])
    proto.handle(0.6, MessageReceived(PredictionMessage(5, 1, (0.0, 1.0, 0.0))))
    _, actions = step(proto, 1.0)  # weight 0.2 + c = 1.2: p = (0.6, 1.5, 0.1) / 2.2; own P at class 1 is 0.3
    assert proto.view().I.tolist() == pytest.approx([0.6 / 2.2, 1.5 / 2.2, 0.1 / 2.2], abs=1e-9)
    assert beliefs(actions) == [(F, F, F)]
    warm = robot("entropy")
    warm.handle(0.0, Started())
    warm.handle(0.1, PredictionReady(np.array([0.45, 0.05, 0.0])))  # un-normalised, as P is while it warms up
    _, actions = step(warm, 0.5)
    assert not beliefs(actions) and not warm.view().b.any()  # 0.45 <= 0.5 (0.9 once normalised)


# --------------------------------------------------------------------------- neighbour variance (neighborv.py)


def test_variance_trace_mean_disagreement_reset_and_frozen_count():
    proto = robot("variance", belief={"eps": 0.02, "off": 0.15, "hyst": 2})
    proto.handle(0.0, Started())
    proto.handle(0.1, PredictionReady(np.array([0.75, 0.125, 0.125])))
    _, actions = step(proto, 0.5)  # no neighbour: d = NaN, the count does not move
    assert math.isnan(proto.view().extra["d"][0]) and proto.view().extra["counts"] == (0, 0, 0)
    proto.handle(0.6, MessageReceived(PredictionMessage(4, 1, (0.75, 0.25, 0.0))))
    step(proto, 1.0)
    _, actions = step(proto, 1.5)  # d_0 = 0 twice: count 2
    assert beliefs(actions) == [(T, F, F)]
    _, actions = step(proto, 4.0)  # robot 4 not heard for 3.4 s: forgotten, d = NaN, count frozen at 2
    assert proto.view().extra["live"] == () and proto.view().extra["counts"] == (2, 0, 0) and not beliefs(actions)
    for j in (5, 6, 7):  # each 0.125 below at class 0: mean 0.015625 <= eps (the sum, 0.047, would not be)
        proto.handle(4.1, MessageReceived(PredictionMessage(j, 1, (0.625, 0.25, 0.125))))
    step(proto, 4.5)
    assert proto.view().extra["counts"] == (3, 0, 0) and proto.view().extra["d"][0] == pytest.approx(0.015625)
    proto.handle(4.6, MessageReceived(PredictionMessage(5, 2, (0.25, 0.75, 0.0))))
    _, actions = step(proto, 5.0)  # mean of 0.25, 0.015625, 0.015625 = 0.09375: between eps and off, kept
    assert proto.view().extra["counts"] == (3, 0, 0)
    for j in (6, 7):
        proto.handle(5.1, MessageReceived(PredictionMessage(j, 2, (0.25, 0.75, 0.0))))
    _, actions = step(proto, 5.5)  # d_0 = 0.25 > off: reset to 0 (not a decrement)
    assert proto.view().extra["counts"] == (0, 0, 0) and beliefs(actions) == [(F, F, F)]
    proto.handle(5.6, PredictionReady(np.array([0.25, 0.625, 0.125])))
    step(proto, 6.0)  # w = argmax own P = 1: the others reset, d_1 = 0.125^2 for each neighbour: counts up
    assert proto.view().extra["counts"] == (0, 1, 0)


# --------------------------------------------------------------------------- syncsbc check on the authors' variants

#: Checks an authors' Stage-1 variant fails under ``syncsbc check``, and a fragment of the reason (docs/protocols.md).
FINDINGS = {
    "sample_hold": {},
    "pure_sh": {},
    "averaging": {"invariants": "authors_belief_single: the authors' per-class counters believe classes [0, 1, 2] at once"},
    "entropy": {},
    "variance": {},
}


@pytest.mark.parametrize("name", sorted(FINDINGS))
def test_check_reports_each_authors_variants_findings(name):
    from syncsbc.testing.checks import check_protocol

    report = check_protocol(AUTHORS_STACKS[name], examples=8, seed=1, agreement_examples=1, liveness_examples=1,
                            shrink=False)
    failed = {r.name: r.detail for r in report.results if not r.ok}
    assert set(failed) == set(FINDINGS[name]), failed
    for check, fragment in FINDINGS[name].items():
        assert fragment in failed[check]


@pytest.mark.parametrize("name", ["sample_hold", "pure_sh"])
def test_the_kit_names_the_first_step_rule_on_a_schedule_that_reaches_it(name):
    """A restarted robot that predicts and hears a neighbour before its first step samples I = P without a
    trigger: the random search of ``syncsbc check`` rarely builds this schedule (above), the kit judges it."""
    from syncsbc.testing.checks import schedule_failures

    ops = [("tick", 0.5), ("restart", 0), ("predict", 0, (0.9, 0.05, 0.05)), ("deliver", 0, 0), ("deliver", 1, 0),
           ("tick", 0.5)]
    failures = schedule_failures(AUTHORS_STACKS[name], ops)
    assert set(failures) == {"invariants"}
    assert "held state changed on TimerFired without a trigger (authors' rule: the first step sets I = P" in \
        failures["invariants"].message
    ours = schedule_failures(STACKS[name], ops)
    assert not ours
