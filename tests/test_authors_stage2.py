"""The authors' Stage-2 rules (stage2/esb.py, stage2/esi.py) against hand-computed traces.

Each test feeds one robot a trace - predictions, neighbour messages, timer firings at chosen local
times - and checks, step by step, the belief, the messages and the conclusion the authors' function
would produce. P = p exactly (alpha 1, no ramp), so the arithmetic is the authors' alone.
"""

from __future__ import annotations

import numpy as np
import pytest

from syncsbc.protocols.authors import AUTHORS_STACKS
from syncsbc.protocols.authors.esb import GOSSIP_QUIET, GOSSIP_REREAD, GOSSIP_ROLL, AuthorsESB
from syncsbc.protocols.authors.esi import IBS_QUIET, AuthorsESI
from syncsbc.protocols.authors.gossip import AuthorsGossip
from syncsbc.protocols.authors.ibs import PiggybackMessage, swarm_view
from syncsbc.protocols.base import (Broadcast, InternalBeliefChanged, MessageReceived, PredictionReady, Started,
                                    SyncBeliefChanged, TimerFired)
from syncsbc.protocols.stack import STEP
from syncsbc.protocols.stacks import ibs_keys_never_decrease
from syncsbc.protocols.sync.gossip import GossipMessage
from syncsbc.protocols.sync.ibs import FREE, Lane
from syncsbc.protocols.trigger import StateMessage

T, F = True, False
EXACT = {"alpha_start": 1.0, "alpha_end": 1.0, "ramp_steps": 1}  # alpha 1: P = the last prediction


def sent(actions, kind=None):
    return [a.message for a in actions if isinstance(a, Broadcast) and (kind is None or a.message.kind == kind)]


def s_of(actions):
    return [a.s for a in actions if isinstance(a, SyncBeliefChanged)]


def b_of(actions):
    return [a.b for a in actions if isinstance(a, InternalBeliefChanged)]


def timer(robot, now, name):
    return robot.handle(now, TimerFired(name))


def hear(robot, now, message):
    return robot.handle(now, MessageReceived(message))


def predict(robot, now, p):
    return robot.handle(now, PredictionReady(np.array(p, dtype=float)))


# --------------------------------------------------------------------------- Boolean gossip


def test_roll_sets_z_to_b_and_moves_last_update_only_when_z_changes():
    g = AuthorsGossip(3, now=0.0)
    m = g.roll(0.8, (T, F, F), sender=0)
    assert (m.epoch, m.bits, g.last_update_s, g.published_epoch) == (1, (T, F, F), 0.8, 1)
    m = g.roll(1.6, (T, F, F), sender=0)
    assert (m.epoch, m.bits, g.last_update_s) == (2, (T, F, F), 0.8)  # z unchanged: last_update stays


def test_reread_ands_stale_epochs_and_publishes_once_per_changing_neighbour():
    g = AuthorsGossip(3)
    g.roll(0.8, (T, F, F), 0)
    g.roll(1.6, (T, F, F), 0)  # epoch 2
    # neighbour 1 is at epoch 1 (older) and rejects class 0; neighbour 2 agrees: only 1 changes z
    out = g.reread(1.75, [(1, 1, (F, F, F)), (2, 2, (T, F, F))], (T, F, F), 0)
    assert [(m.epoch, m.bits) for m in out] == [(2, (F, F, F))]
    assert (g.epoch, g.bits, g.last_update_s) == (2, (F, F, F), 1.75)


def test_adoption_resets_z_to_b_and_resets_last_update_without_a_change_of_bits():
    g = AuthorsGossip(3)
    g.roll(0.8, (T, F, F), 0)  # epoch 1, z = (T, F, F), last_update 0.8
    out = g.reread(2.0, [(1, 5, (T, F, F))], (T, F, F), 0)
    assert [(m.epoch, m.bits) for m in out] == [(5, (T, F, F))]  # published: the epoch was adopted
    assert g.last_update_s == 2.0  # although no bit changed
    # z is reset to b at the adoption: a bit cleared by an older neighbour comes back
    g = AuthorsGossip(3)
    g.roll(0.8, (T, F, F), 0)
    g.reread(1.0, [(1, 0, (F, F, F))], (T, F, F), 0)
    assert g.bits == (F, F, F)
    g.reread(1.25, [(2, 3, (T, T, F))], (T, F, F), 0)
    assert (g.epoch, g.bits) == (3, (T, F, F))


def test_two_higher_epochs_in_one_reread_are_both_adopted_and_can_lower_the_epoch():
    g = AuthorsGossip(3)
    g.roll(0.8, (T, F, F), 0)  # published epoch 1
    out = g.reread(1.0, [(1, 7, (F, F, F)), (2, 6, (T, F, F))], (T, F, F), 0)
    # 1: adopt 7, z = b AND (F,F,F) = (F,F,F); 2: 1 < 6 (the epoch published before the re-read), adopt 6, z = b again
    assert [(m.epoch, m.bits) for m in out] == [(7, (F, F, F)), (6, (T, F, F))]
    assert (g.epoch, g.bits, g.published_epoch) == (6, (T, F, F), 6)


def test_anomaly_counts_at_every_reread_against_z_with_a_floor_of_minus_one():
    g = AuthorsGossip(3, up=2.0, down=1.0)
    g.roll(0.8, (T, F, F), 0)
    g.reread(1.0, [(1, 1, (T, F, F))], (T, F, F), 0)
    assert g.anomaly_count == -1.0  # agreement on class 0 while the count was 0
    g.reread(1.25, [(1, 1, (T, F, F))], (T, F, F), 0)
    assert g.anomaly_count == -1.0  # the same stale message again: no decrement below 0 - 1
    g.reread(1.5, [(1, 1, (F, T, F))], (T, F, F), 0)
    assert g.anomaly_count == 1.0  # +2: neighbour asserts class 1, z rejects it (z is then ANDed to empty)
    g.reread(1.75, [(1, 1, (F, T, F))], (T, F, F), 0)
    assert g.anomaly_count == 3.0  # counted again at the next re-read of the same message


def test_quiet_is_strictly_more_than_quiet_s():
    g = AuthorsGossip(3, now=0.0)
    assert not g.quiet(3.0, 3.0) and g.quiet(3.0001, 3.0)


# --------------------------------------------------------------------------- ESB: the Sample-and-Hold step


def test_esb_step_uses_n_i_before_the_sample_and_the_first_step_holds_p_without_sending():
    r = AuthorsESB(0, 3, smoothing=EXACT, trigger={"sigma": 1.0},
                   belief={"tau": 0.6, "rho": 0.018, "hyst": 2})
    r.handle(0.0, Started())
    hear(r, 0.1, StateMessage(sender=1, seq=1, state=(0.8, 0.1, 0.1)))
    predict(r, 0.2, (0.7, 0.2, 0.1))
    a = timer(r, 0.5, STEP)
    v = r.view()
    # first step: I = P; s_s = 0.1^2 + 0.1^2 = 0.02 > sigma * ... r_s = 0 < 0.02: no trigger, nothing sent
    assert np.allclose(v.I, [0.7, 0.2, 0.1]) and not v.extra["fired"] and sent(a) == []
    assert v.extra["n_i"] == pytest.approx(0.02)
    assert v.extra["counts"] == (0, 0, 0)  # 0.7 >= tau but s_s 0.02 > rho 0.018: neither qualifies nor fails
    predict(r, 0.6, (0.9, 0.05, 0.05))
    a = timer(r, 1.0, STEP)
    v = r.view()
    # r_s = 0.2^2 + 0.15^2 + 0.05^2 = 0.065 >= 1.0 * 0.02: fire, send I = P
    assert v.extra["fired"] and v.extra["E"] == pytest.approx(0.065)
    assert [m.state for m in sent(a, "state")] == [pytest.approx((0.9, 0.05, 0.05))]
    # the counter runs on s_s before the sample (0.02 > rho): no count; after it (0.015) it would qualify
    assert v.extra["n_i"] == pytest.approx(0.02) and v.extra["counts"] == (0, 0, 0)
    a = timer(r, 1.5, STEP)
    v = r.view()
    # now s_s = ||(0.9,.05,.05) - (0.8,.1,.1)||^2 = 0.015 <= rho: qualifies class 0; r_s = 0 < 0.015: no send
    assert v.extra["n_i"] == pytest.approx(0.015) and v.extra["counts"] == (1, 0, 0) and sent(a) == []
    timer(r, 2.0, STEP)
    assert r.view().extra["counts"] == (2, 0, 0) and r.b == (T, F, F)


def test_esb_with_no_disagreement_fires_and_sends_every_step():
    r = AuthorsESB(0, 3, smoothing=EXACT)
    r.handle(0.0, Started())
    predict(r, 0.1, (0.9, 0.05, 0.05))
    for k in range(1, 5):
        a = timer(r, 0.5 * k, STEP)
        assert r.view().extra["fired"] and len(sent(a, "state")) == 1  # r_s = 0 >= sigma * 0


# --------------------------------------------------------------------------- ESB: gossip and conclusion


def _believing_esb(**kw):
    """Robot 0 believing class 0 from its first step at 0.5 s (hyst 1), its first roll at 0.8 s."""
    r = AuthorsESB(0, 3, smoothing=EXACT, belief={"hyst": 1}, **kw)
    r.handle(0.0, Started())
    predict(r, 0.1, (0.9, 0.05, 0.05))
    assert b_of(timer(r, 0.5, STEP)) == [(T, F, F)]
    a = timer(r, 0.8, GOSSIP_ROLL)
    assert [(m.epoch, m.bits) for m in sent(a, "gossip")] == [(1, (T, F, F))]
    return r


def test_esb_concludes_after_quiet_is_retracted_by_an_adoption_and_records_the_latest_time():
    r = _believing_esb()
    hear(r, 0.9, GossipMessage(sender=1, epoch=1, bits=(T, F, F)))
    assert sent(timer(r, 1.0, GOSSIP_REREAD)) == []  # same epoch, same bits: nothing to publish
    assert s_of(timer(r, 3.6, GOSSIP_QUIET)) == []  # 3.6 - 0.8 = 2.8 s: not quiet
    assert s_of(timer(r, 4.0, GOSSIP_QUIET)) == [(T, F, F)]  # 3.2 s > 3 s: s = z
    assert r.view().extra["latest_positive_s"] == 4.0
    # a neighbour at a higher epoch with the same bits: adopted, published, and the quiet timer restarts
    hear(r, 4.1, GossipMessage(sender=1, epoch=5, bits=(T, F, F)))
    a = timer(r, 4.25, GOSSIP_REREAD)
    assert [(m.epoch, m.bits) for m in sent(a, "gossip")] == [(5, (T, F, F))]
    assert s_of(timer(r, 4.4, GOSSIP_QUIET)) == [(F, F, F)]  # retracted although b and z still say class 0
    assert r.view().extra["latest_positive_s"] is None
    assert s_of(timer(r, 7.2, GOSSIP_QUIET)) == []  # 2.95 s
    assert s_of(timer(r, 7.6, GOSSIP_QUIET)) == [(T, F, F)]
    assert r.view().extra["latest_positive_s"] == 7.6  # the latest conclusion, not the first


def test_esb_reads_a_live_neighbour_without_gossip_as_epoch_0_and_no_bits():
    r = _believing_esb()
    hear(r, 0.9, StateMessage(sender=2, seq=1, state=(0.9, 0.05, 0.05)))  # heard, but no gossip from it
    a = timer(r, 1.0, GOSSIP_REREAD)
    assert [(m.epoch, m.bits) for m in sent(a, "gossip")] == [(1, (F, F, F))]
    assert r.view().extra["bits"] == (F, F, F)


def test_esb_anomaly_is_the_raw_count_squashed_only_in_the_view():
    r = _believing_esb(anomaly={"half": 10.0})
    hear(r, 0.9, GossipMessage(sender=1, epoch=1, bits=(F, T, F)))
    for k, t in enumerate((1.0, 1.25, 1.5)):
        timer(r, t, GOSSIP_REREAD)
    # +2 at the first re-read (z then ANDed to empty), +2 again at each re-read of the same message
    assert r.view().extra["anomaly_count"] == 6.0
    assert r.view().anomaly == pytest.approx(6.0 / 16.0)


# --------------------------------------------------------------------------- IBS: the view


def test_swarm_view_takes_the_greatest_key_and_unites_members_at_it():
    a = (Lane(2, FREE, frozenset({1})), Lane(0, FREE, frozenset({4})), Lane(1, 3, frozenset()))
    b = (Lane(2, FREE, frozenset({2})), Lane(1, FREE, frozenset({5})), Lane(1, FREE, frozenset({6})))
    v = swarm_view([a, b], 3)
    assert v == (Lane(2, FREE, frozenset({1, 2})), Lane(1, FREE, frozenset({5})), Lane(1, 3, frozenset()))


def test_esi_view_goes_back_when_the_top_key_leaves_range():
    r = AuthorsESI(0, 3, smoothing=EXACT)
    r.handle(0.0, Started())
    before = r.view()
    hear(r, 0.1, PiggybackMessage(sender=1, state=(0.1, 0.1, 0.8), lanes=((0, FREE, ()), (0, FREE, ()), (5, 1, (1,)))))
    mid = r.view()
    assert mid.extra["lanes"][2] == (5, 1, (1,))
    timer(r, 3.2, IBS_QUIET)  # robot 1 not heard for 3.1 s > neighbour_ttl_s: out of range
    after = r.view()
    assert after.extra["lanes"][2] == (0, FREE, ())
    assert ibs_keys_never_decrease(r, 3.2, mid, after, TimerFired(IBS_QUIET), []) is not None
    assert ibs_keys_never_decrease(r, 0.1, before, mid, None, []) is None


# --------------------------------------------------------------------------- ESI: trigger and tokens


def _lanes(*lanes):
    return tuple((e, o, tuple(m)) for e, o, m in lanes)


def test_esi_trigger_skips_the_belief_update_until_an_extended_condition_holds():
    r = AuthorsESI(0, 3, smoothing=EXACT, trigger={"sigma": 100.0}, belief={"hyst": 1})
    r.handle(0.0, Started())
    # neighbour 1 lists itself and robot 0 in lane 0: not helpless, robot 0 informed, no token held
    hear(r, 0.1, PiggybackMessage(sender=1, state=(0.8, 0.1, 0.1), lanes=_lanes((0, FREE, (0, 1)), (0, FREE, ()), (0, FREE, ()))))
    predict(r, 0.2, (0.9, 0.05, 0.05))
    a = timer(r, 0.5, STEP)
    v = r.view()
    # r_s = 0 < 100 * 0.015: no fire; the first step still holds I = P, but the counter does not run
    assert not v.extra["fired"] and sent(a) == [] and v.extra["counts"] == (0, 0, 0)
    assert np.allclose(v.I, [0.9, 0.05, 0.05]) and v.extra["n_i"] == pytest.approx(0.015)
    predict(r, 0.6, (0.2, 0.7, 0.1))
    a = timer(r, 1.0, STEP)
    v = r.view()
    # r_s = 0.49 + 0.4225 + 0.0025 = 0.915 < 100 * 0.015: still nothing; counts frozen, I unchanged
    assert not v.extra["fired"] and sent(a) == [] and v.extra["counts"] == (0, 0, 0)
    assert v.extra["E"] == pytest.approx(0.915) and np.allclose(v.I, [0.9, 0.05, 0.05])
    # the neighbour drops robot 0 from every lane: robot 0 is in no lane, so the step fires
    hear(r, 1.1, PiggybackMessage(sender=1, state=(0.8, 0.1, 0.1), lanes=_lanes((1, FREE, (1,)), (0, FREE, ()), (0, FREE, ()))))
    a = timer(r, 1.5, STEP)
    v = r.view()
    # sampled: I = (0.2, 0.7, 0.1); s_s before the sample 0.015 <= rho: qualifies class 1 -> b = class 1
    assert v.extra["fired"] and v.extra["counts"] == (0, 1, 0) and r.b == (F, T, F)
    # it claims lane 1 (argmax P, free, robot 0 not listed): epoch max(0, 0) + 1, itself as owner
    (m,) = sent(a, "ibs")
    assert m.lanes == _lanes((1, FREE, (1,)), (1, 0, ()), (0, FREE, ())) and m.state == pytest.approx((0.2, 0.7, 0.1))


def test_esi_claim_settles_one_step_and_commits_the_next_without_echo():
    r = AuthorsESI(0, 3, smoothing=EXACT, belief={"hyst": 1})
    r.handle(0.0, Started())
    # a live neighbour that never echoes anything (it lists nobody)
    hear(r, 0.1, PiggybackMessage(sender=1, state=(0.9, 0.05, 0.05), lanes=_lanes((0, FREE, ()), (0, FREE, ()), (0, FREE, ()))))
    predict(r, 0.2, (0.9, 0.05, 0.05))
    (m,) = sent(timer(r, 0.5, STEP), "ibs")
    assert r.edit == "claim" and m.lanes[0] == (1, 0, ())
    hear(r, 0.6, PiggybackMessage(sender=1, state=(0.9, 0.05, 0.05), lanes=_lanes((0, FREE, ()), (0, FREE, ()), (0, FREE, ()))))
    assert sent(timer(r, 1.0, STEP)) == [] and r.edit == "settle"  # holds the token: fires, publishes nothing
    (m,) = sent(timer(r, 1.5, STEP), "ibs")
    assert r.edit == "commit" and m.lanes[0] == (2, FREE, (0,))  # epoch + 1, released, robot 0 added
    (m,) = sent(timer(r, 2.0, STEP), "ibs")  # robot 1 is in no lane (help_flag): fires and publishes the view
    assert r.edit == "view" and m.lanes[0] == (2, FREE, (0,))


def test_esi_claim_is_dropped_when_a_greater_claim_is_seen():
    r = AuthorsESI(0, 3, smoothing=EXACT, belief={"hyst": 1})
    r.handle(0.0, Started())
    predict(r, 0.2, (0.9, 0.05, 0.05))
    timer(r, 0.5, STEP)
    assert r.view().extra["record"][0] == 1
    hear(r, 0.6, PiggybackMessage(sender=2, state=(0.9, 0.05, 0.05), lanes=_lanes((1, 2, ()), (0, FREE, ()), (0, FREE, ()))))
    a = timer(r, 1.0, STEP)  # (1, 2) > (1, 0): robot 2 holds lane 0, robot 0 yields and publishes the view
    assert r.edit == "view" and r.view().extra["record"][0] is None
    assert sent(a, "ibs")[0].lanes[0] == (1, 2, ())


def test_esi_5c8d1c2_edits_membership_without_a_token():
    r = AuthorsESI(0, 3, smoothing=EXACT, belief={"hyst": 1}, ibs={"version": "5c8d1c2"})
    r.handle(0.0, Started())
    predict(r, 0.2, (0.9, 0.05, 0.05))
    (m,) = sent(timer(r, 0.5, STEP), "ibs")
    assert m.lanes == _lanes((0, FREE, (0,)), (0, FREE, ()), (0, FREE, ()))  # joined at once, key unchanged


def test_esi_edits_the_lane_of_argmax_p_and_concludes_on_the_lowest_fitting_lane():
    r = AuthorsESI(0, 3, smoothing=EXACT, belief={"hyst": 2}, ibs={"version": "5c8d1c2"})
    r.handle(0.0, Started())
    predict(r, 0.2, (0.9, 0.05, 0.05))
    timer(r, 0.5, STEP)  # counts (1, 0, 0), b empty: lane 0 not joined
    timer(r, 1.0, STEP)  # b = class 0: joins lane 0
    predict(r, 1.2, (0.1, 0.8, 0.1))
    timer(r, 1.5, STEP)  # qualifies class 1: counts (0, 1, 0), b empty; lane 1 edited (argmax P), lane 0 kept
    assert r.b == (F, F, F) and r.view().extra["own_lanes"][0] == (0, FREE, (0,))
    timer(r, 2.0, STEP)  # b = class 1: joins lane 1, still listed in lane 0
    own = r.view().extra["own_lanes"]
    assert own[0] == (0, FREE, (0,)) and own[1] == (0, FREE, (0,))
    assert s_of(timer(r, 2.1, IBS_QUIET)) == []  # the view changed since the last check
    assert s_of(timer(r, 4.2, IBS_QUIET)) == []  # quiet (2.1 s > 2 s): stability starts
    assert s_of(timer(r, 5.3, IBS_QUIET)) == [(T, F, F)]  # stable 1.1 s > 1 s: lanes 0 and 1 fit, s = lane 0
    assert r.b == (F, T, F) and r.view().extra["latest_positive_s"] == 5.3


def test_esi_keeps_s_at_checks_that_do_not_conclude_and_clears_it_when_no_lane_fits():
    r = AuthorsESI(0, 3, smoothing=EXACT, belief={"hyst": 1}, ibs={"version": "5c8d1c2"})
    r.handle(0.0, Started())
    predict(r, 0.2, (0.9, 0.05, 0.05))
    timer(r, 0.5, STEP)  # joins lane 0
    timer(r, 0.6, IBS_QUIET)
    timer(r, 2.7, IBS_QUIET)
    assert s_of(timer(r, 3.8, IBS_QUIET)) == [(T, F, F)]
    # a neighbour appears, listed in lane 2 only: the view changes, so the next check is not quiet - s is kept
    hear(r, 3.9, PiggybackMessage(sender=1, state=(0.1, 0.1, 0.8), lanes=_lanes((0, FREE, ()), (0, FREE, ()), (1, FREE, (1,)))))
    assert s_of(timer(r, 4.2, IBS_QUIET)) == []
    hear(r, 6.0, PiggybackMessage(sender=1, state=(0.1, 0.1, 0.8), lanes=_lanes((0, FREE, ()), (0, FREE, ()), (1, FREE, (1,)))))
    assert s_of(timer(r, 6.3, IBS_QUIET)) == []  # quiet again (2.1 s): stability restarts
    # stable 1.1 s: it concludes, and lane 0 no longer lists every robot in range ({0, 1}): s is cleared
    assert s_of(timer(r, 7.4, IBS_QUIET)) == [(F, F, F)]
    assert r.view().extra["latest_positive_s"] is None


# --------------------------------------------------------------------------- the conformance kit on the authors' stacks


@pytest.mark.parametrize("name", ["esb", "esi"])
def test_kit_reports_exactly_the_authors_findings(name):
    """The schedule checks fail exactly where the class says the authors' rules break ours, and say why."""
    from syncsbc.testing.checks import SCHEDULE_CHECKS, check_protocol

    cls = AUTHORS_STACKS[name]
    report = check_protocol(cls, examples=2, seed=0, shrink=False, only=SCHEDULE_CHECKS)
    assert set(report.failed) == set(cls.FINDINGS) & set(SCHEDULE_CHECKS)
    results = {r.name: r for r in report.results}
    assert "(authors' rule:" in results["invariants"].detail
    if name == "esi":  # the counts froze on a step the trigger skipped, where the rule qualifies a class
        assert results["specs"].detail.split(": ", 1)[1].startswith("counter: hysteresis counts went from")
        assert "the step qualifies" in results["specs"].detail or "the step fails" in results["specs"].detail


@pytest.mark.parametrize("name", ["esb", "esi"])
def test_kit_agreement_and_liveness_report_exactly_the_authors_findings(name):
    """Robots boot at drawn offsets: the authors' ESB, which concludes only in lockstep, fails agreement
    and liveness and says why; their ESI holds both. With every boot at 0 (the kit's old blind spot) both pass."""
    from syncsbc.testing.checks import HARNESS_CHECKS, check_protocol
    from syncsbc.testing.replay import replay_agreement

    cls = AUTHORS_STACKS[name]
    kw = dict(seed=0, only=HARNESS_CHECKS, shrink=False, agreement_examples=1, liveness_examples=1, horizon_s=60.0)
    report = check_protocol(cls, **kw)
    assert set(report.failed) == set(cls.FINDINGS) & set(HARNESS_CHECKS), [(r.name, r.detail) for r in report.results]
    for r in report.results:
        if r.ok:
            continue
        assert "(boots at [0, " in r.detail and "booting all at t = 0 the same robots do conclude" in r.detail
        doc = r.counterexample
        assert len(doc["start_s"]) == doc["graph"]["n"] and max(doc["start_s"]) > 0
        assert replay_agreement(doc).final("s") == [(F, F, F)] * doc["graph"]["n"]  # the offsets replay
    lockstep = check_protocol(cls, boot_jitter_s=0.0, **kw)
    assert lockstep.valid, [(r.name, r.detail) for r in lockstep.results]


def test_authors_esb_never_concludes_when_robots_boot_out_of_phase():
    """Every roll of the robot ahead in phase is adopted by the others, and each adoption restarts their
    quiet timer although no bit changes: with staggered boots nobody is ever quiet. In lockstep it concludes.
    (The kit's agreement and liveness checks draw such boots and fail it: see above.)"""
    from syncsbc.protocols import ESB
    from syncsbc.testing import Harness, complete, noisy_predictions

    def final(cls, start_s):
        h = Harness([cls(i, 3) for i in range(4)], complete(4), predictions=noisy_predictions(1, 3, margin=3.0, noise=0.3),
                    delay_s=0.01, start_s=start_s)
        return h.run(30.0).final("s")

    staggered = [0.0, 0.13, 0.29, 0.41]
    assert final(AUTHORS_STACKS["esb"], staggered) == [(F, F, F)] * 4
    assert final(AUTHORS_STACKS["esb"], [0.0] * 4) == [(F, T, F)] * 4
    assert final(ESB, staggered) == [(F, T, F)] * 4
