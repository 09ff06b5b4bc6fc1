"""EWMA: stays in the simplex when started in it; under a constant one-hot input its class never decreases."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from syncsbc.protocols.smoothing import Ewma
from syncsbc.testing.strategies import probability_vectors

M = 3
alphas = st.floats(0.01, 1.0)
ramps = st.integers(0, 40)


@given(alphas, alphas, ramps, st.lists(probability_vectors(M), min_size=1, max_size=60))
def test_ewma_stays_in_the_simplex_when_started_in_it(a0, a1, ramp, ps):
    ewma = Ewma(M, a0, a1, ramp, init="first")
    for p in ps:
        P = ewma.update(np.array(p))
        assert np.all(P >= -1e-12)
        assert abs(P.sum() - 1.0) <= 1e-9


@given(alphas, alphas, ramps, st.sampled_from(["zero", "first"]), probability_vectors(M), st.integers(0, M - 1), st.integers(1, 80))
def test_ewma_class_never_decreases_under_constant_one_hot(a0, a1, ramp, init, p0, k, steps):
    ewma = Ewma(M, a0, a1, ramp, init=init)
    ewma.update(np.array(p0))
    target = np.eye(M)[k]
    previous = ewma.value[k]
    for _ in range(steps):
        P = ewma.update(target)
        assert P[k] >= previous
        assert P[k] <= 1.0
        previous = P[k]


@given(alphas, alphas, st.integers(1, 40))
def test_ramp_goes_linearly_from_start_to_end_then_holds(a0, a1, ramp):
    ewma = Ewma(M, a0, a1, ramp)
    seen = []
    for _ in range(ramp + 5):
        seen.append(ewma.alpha())
        ewma.update(np.full(M, 1 / M))
    assert seen[0] == pytest.approx(a0)
    assert all(a == pytest.approx(a1) for a in seen[ramp:])  # no sawtooth: it holds at the end value
    steps = np.diff(seen[: ramp + 1])
    assert np.allclose(steps, (a1 - a0) / ramp)


def test_constant_alpha_and_inits():
    ewma = Ewma(M, 0.05, 0.3, 0, init="zero")
    assert np.array_equal(ewma.value, np.zeros(M))
    assert ewma.alpha() == 0.3
    assert np.allclose(ewma.update(np.array([1.0, 0, 0])), [0.3, 0, 0])
    first = Ewma(M, init="first")
    assert first.value is None
    assert np.allclose(first.update(np.array([0.2, 0.3, 0.5])), [0.2, 0.3, 0.5])
    with pytest.raises(ValueError):
        Ewma(M, 0.0, 0.4)
    with pytest.raises(ValueError):
        Ewma(M, init="last")
    with pytest.raises(ValueError):
        first.update(np.ones(M + 1))
