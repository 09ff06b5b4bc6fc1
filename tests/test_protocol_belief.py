"""Stage-1 rules: every b_i is one-hot or zero, and a class turns on only after hyst qualifying steps."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from syncsbc.protocols.belief.averaging import AveragingBelief, average_step
from syncsbc.protocols.belief.entropy import EntropyFusionBelief, certainty, support
from syncsbc.protocols.belief.hysteresis import HysteresisCounter
from syncsbc.protocols.belief.sample_hold import SampleHoldBelief
from syncsbc.protocols.belief.variance import NeighbourVarianceBelief, select
from syncsbc.protocols.onehot import is_one_hot_or_zero
from syncsbc.testing.strategies import probability_vectors

M = 3
vectors = probability_vectors(M)
verdicts = st.tuples(st.integers(0, M - 1), st.booleans(), st.booleans()).map(lambda v: (v[0], v[1], v[2] and not v[1]))


@given(st.integers(1, 6), st.lists(verdicts, max_size=80))
def test_counter_belief_is_one_hot_and_turns_on_only_after_hyst_qualifying_steps(hyst, steps):
    counter = HysteresisCounter(M, hyst)
    previous = counter.belief()
    streak = [0] * M  # qualifying steps for k since the last step that reset k
    for w, qualifies, fails in steps:
        if qualifies:
            streak = [s + 1 if k == w else 0 for k, s in enumerate(streak)]
        b = counter.step(w, qualifies, fails)
        assert is_one_hot_or_zero(b)
        for k in range(M):
            if b[k] and not previous[k]:
                assert qualifies and w == k
                assert streak[k] >= hyst
        previous = b


@given(st.integers(1, 6), st.lists(st.tuples(vectors, st.floats(0.0, 12.0)), max_size=60))
def test_sample_and_hold_turns_on_after_hyst_steps_with_I_w_above_tau_and_n_below_rho(hyst, inputs):
    rule = SampleHoldBelief(M, tau=0.616, rho=5.76, hyst=hyst)
    previous = rule.counter.belief()
    run = [0] * M
    for I, n in inputs:
        I = np.array(I)
        w = int(np.argmax(I))
        if I[w] >= 0.616 and n <= 5.76:
            run = [r + 1 if k == w else 0 for k, r in enumerate(run)]
        b = rule.update(I, n)
        assert is_one_hot_or_zero(b)
        for k in range(M):
            if b[k] and not previous[k]:
                assert w == k and I[k] >= 0.616 and n <= 5.76 and run[k] >= hyst
        previous = b


def test_sample_and_hold_off_thresholds_count_down():
    rule = SampleHoldBelief(M, hyst=2)
    high = np.array([0.9, 0.05, 0.05])
    assert rule.update(high, 0.0) == (False, False, False)
    assert rule.update(high, 0.0) == (True, False, False)
    assert rule.update(high, 6.0) == (True, False, False)  # between rho and rho_off: counts kept
    assert rule.update(high, 11.0) == (False, False, False)  # n_i > rho_off counts down
    assert rule.counter.counts == [1, 0, 0]
    with pytest.raises(ValueError):
        HysteresisCounter(M, 0)


@given(st.integers(1, 4), st.lists(st.tuples(vectors, st.lists(vectors, max_size=4)), min_size=1, max_size=40))
def test_other_stage1_rules_give_one_hot_or_zero(hyst, inputs):
    avg = AveragingBelief(M, hyst=hyst)
    ent = EntropyFusionBelief(M, hyst=hyst)
    var = NeighbourVarianceBelief(M, hyst=hyst)
    for P, heard in inputs:
        P = np.array(P)
        heard = [np.array(h) for h in heard]
        assert is_one_hot_or_zero(avg.update(P, heard))
        assert np.all(avg.x >= -1e-12) and abs(avg.x.sum() - 1) < 1e-9  # stays in the simplex
        assert is_one_hot_or_zero(ent.update(P, [EntropyFusionBelief.choice(h) for h in heard]))
        assert np.all((ent.support >= 0) & (ent.support <= 1 + 1e-12))
        assert is_one_hot_or_zero(var.update(P, heard))


def test_averaging_mixes_own_prediction_with_heard_values():
    x = average_step(np.array([1.0, 0, 0]), [np.array([0, 1.0, 0]), np.array([0, 1.0, 0])])
    assert np.allclose(x, [1 / 3, 2 / 3, 0])


def test_entropy_certainty_and_support():
    assert certainty(np.array([1.0, 0, 0])) == pytest.approx(1.0)
    assert certainty(np.full(M, 1 / M)) == pytest.approx(0.0)
    assert certainty(np.zeros(M)) == 0.0
    s = support(M, (0, 1.0), [(0, 0.5), (2, 1.0)])
    assert np.allclose(s, [0.5, 0, 1 / 3])


def test_variance_selects_lowest_disagreement_candidate_not_an_unsupported_class():
    P = np.array([0.9, 0.1, 0.0])
    d = np.array([0.02, 0.01, 0.0])  # class 2 has the lowest disagreement: nobody believes in it
    assert int(np.argmin(d)) == 2
    assert select(P, d, on=0.5) == (0, True)
    assert select(np.array([0.4, 0.3, 0.3]), d, on=0.5) == (0, False)
