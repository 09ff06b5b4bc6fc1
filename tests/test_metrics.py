"""Swarm metrics on trajectories whose values are known in closed form."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from syncsbc.measure.metrics import METRIC_NAMES, half_diagonal_m, swarm_metrics, swarm_metrics_series

W, H = 1.71, 1.42
R = half_diagonal_m(W, H)


def ring(n: int, radius_m: float, speed_mps: float, ccw: bool = True, centre=(0.8, 0.7)):
    """n robots evenly on a circle, each moving tangentially at speed_mps."""
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    pos = np.c_[np.cos(a), np.sin(a)] * radius_m + np.asarray(centre)
    tangent = np.c_[-np.sin(a), np.cos(a)] * (1 if ccw else -1)
    return pos, tangent * speed_mps


def test_half_diagonal():
    assert R == pytest.approx(0.5 * np.hypot(1.71, 1.42))
    with pytest.raises(ValueError):
        half_diagonal_m(0, 1)


def test_keys_and_types():
    pos, vel = ring(8, 0.3, 0.05)
    m = swarm_metrics(pos, vel, W, H)
    assert tuple(m) == METRIC_NAMES
    assert all(isinstance(v, float) for v in m.values())


def test_all_at_one_point_is_zero_spread():
    pos = np.full((8, 2), 0.5)
    vel = np.tile([0.03, -0.04], (8, 1))
    m = swarm_metrics(pos, vel, W, H)
    assert m["scatter"] == 0 and m["radial_variance"] == 0
    assert m["average_speed"] == pytest.approx(0.05)
    assert m["angular_momentum"] == 0 and m["group_rotation"] == 0  # d_i = 0 contributes 0, not NaN


@pytest.mark.parametrize("ccw, sign", [(True, -1.0), (False, 1.0)])
def test_ring_rotating(ccw, sign):
    rho, v = 0.4, 0.07
    m = swarm_metrics(*ring(12, rho, v, ccw), W, H)
    assert m["scatter"] == pytest.approx(rho**2 / R**2)
    assert m["radial_variance"] == pytest.approx(0, abs=1e-15)
    assert m["average_speed"] == pytest.approx(v)
    # v x (x - mu) with y up: counter-clockwise turning is negative.
    assert m["group_rotation"] == pytest.approx(sign * v)
    assert m["angular_momentum"] == pytest.approx(sign * v * rho / R)


def test_radial_motion_has_no_rotation():
    pos, _ = ring(6, 0.3, 0.0)
    outward = (pos - pos.mean(axis=0)) / 0.3 * 0.05
    m = swarm_metrics(pos, outward, W, H)
    assert m["group_rotation"] == pytest.approx(0, abs=1e-15)
    assert m["angular_momentum"] == pytest.approx(0, abs=1e-15)
    assert m["average_speed"] == pytest.approx(0.05)


def test_radial_variance_two_shells():
    # 4 robots at distance 0.2 and 4 at 0.6 from the centroid: mean 0.4, every deviation 0.2.
    a = np.linspace(0, 2 * np.pi, 4, endpoint=False)
    inner = np.c_[np.cos(a), np.sin(a)] * 0.2
    outer = np.c_[np.cos(a + np.pi / 4), np.sin(a + np.pi / 4)] * 0.6
    pos = np.r_[inner, outer] + 0.7  # each shell is centred, so the centroid is (0.7, 0.7)
    m = swarm_metrics(pos, np.zeros_like(pos), W, H)
    assert m["radial_variance"] == pytest.approx(0.2**2 / R**2)
    assert m["scatter"] == pytest.approx((0.2**2 + 0.6**2) / 2 / R**2)
    assert m["average_speed"] == 0


def test_shape_errors():
    with pytest.raises(ValueError):
        swarm_metrics(np.zeros((3, 3)), np.zeros((3, 3)), W, H)
    with pytest.raises(ValueError):
        swarm_metrics(np.zeros((3, 2)), np.zeros((4, 2)), W, H)
    with pytest.raises(ValueError):
        swarm_metrics(np.zeros((0, 2)), np.zeros((0, 2)), W, H)


coords = st.floats(-5, 5, allow_nan=False, width=64)


@given(st.integers(1, 9), st.integers(1, 5), st.data())
def test_series_matches_single_samples_and_invariances(n, t, data):
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    pos = rng.uniform(0, 1.5, (t, n, 2))
    vel = rng.normal(0, 0.05, (t, n, 2))
    series = swarm_metrics_series(pos, vel, W, H)
    shift = np.array([data.draw(coords), data.draw(coords)])
    for k in range(t):
        one = swarm_metrics(pos[k], vel[k], W, H)
        moved = swarm_metrics(pos[k] + shift, vel[k], W, H)
        perm = rng.permutation(n)
        shuffled = swarm_metrics(pos[k][perm], vel[k][perm], W, H)
        mirrored = swarm_metrics(pos[k] * [1, -1], vel[k] * [1, -1], W, H)
        for name in METRIC_NAMES:
            assert series[name][k] == pytest.approx(one[name], abs=1e-12)
            assert moved[name] == pytest.approx(one[name], abs=1e-9)
            assert shuffled[name] == pytest.approx(one[name], abs=1e-12)
        assert 0 <= one["radial_variance"] <= one["scatter"] + 1e-15
        assert abs(one["group_rotation"]) <= one["average_speed"] + 1e-12
        # A mirror image turns the other way.
        assert mirrored["group_rotation"] == pytest.approx(-one["group_rotation"], abs=1e-12)
