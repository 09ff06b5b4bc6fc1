"""Initial placement: the authors' grid, rejection-sampled random poses, explicit poses."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from syncsbc.scenario import Scenario
from syncsbc.scenario.world import (
    ArenaConfig,
    ExplicitPlacement,
    GridPlacement,
    Pose,
    RandomPlacement,
    RobotsConfig,
    check_placement,
)
from syncsbc.sim.placement import initial_poses, wrap_angle


def _pairwise_min(xy: np.ndarray) -> float:
    d = np.sqrt(((xy[:, None, :] - xy[None, :, :]) ** 2).sum(axis=2))
    np.fill_diagonal(d, np.inf)
    return float(d.min())


def test_default_grid_is_the_authors_layout_centred():
    arena, robots = ArenaConfig(), RobotsConfig()
    poses = initial_poses(arena, robots, np.random.default_rng(0))
    assert poses.shape == (8, 3)
    xs, ys = np.unique(poses[:, 0].round(9)), np.unique(poses[:, 1].round(9))
    # The authors' layout: 4 columns 0.38 m apart, 2 rows 0.7 m apart (a balanced grid that fits 1.71 m).
    assert len(xs) == 4 and len(ys) == 2
    np.testing.assert_allclose(np.diff(xs), 0.38)
    np.testing.assert_allclose(np.diff(ys), 0.7)
    assert (xs.min() + xs.max()) / 2 == pytest.approx(1.71 / 2)
    assert (ys.min() + ys.max()) / 2 == pytest.approx(1.42 / 2)
    # Row-major from the bottom left.
    np.testing.assert_allclose(poses[:4, 1], ys.min())
    np.testing.assert_allclose(poses[:4, 0], xs)


def test_grid_columns_and_zero_headings():
    robots = RobotsConfig(count=6, placement=GridPlacement(columns=2, heading="zero"))
    poses = initial_poses(ArenaConfig(), robots, np.random.default_rng(0))
    assert len(np.unique(poses[:, 0].round(9))) == 2
    assert len(np.unique(poses[:, 1].round(9))) == 3
    np.testing.assert_array_equal(poses[:, 2], 0.0)


def test_grid_random_headings_are_seeded_and_wrapped():
    robots = RobotsConfig(count=8)
    a = initial_poses(ArenaConfig(), robots, np.random.default_rng(5))
    b = initial_poses(ArenaConfig(), robots, np.random.default_rng(5))
    c = initial_poses(ArenaConfig(), robots, np.random.default_rng(6))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a[:, 2], c[:, 2])
    assert np.all((a[:, 2] >= -math.pi) & (a[:, 2] < math.pi))
    assert np.unique(a[:, 2]).size == 8


@settings(max_examples=60, deadline=None)
@given(
    count=st.integers(1, 60),
    w=st.floats(0.3, 6.0),
    h=st.floats(0.3, 6.0),
    dx=st.floats(0.12, 0.8),
    dy=st.floats(0.12, 0.8),
    columns=st.one_of(st.none(), st.integers(1, 12)),
    scale=st.booleans(),
)
def test_grid_agrees_with_check_placement(count, w, h, dx, dy, columns, scale):
    """Whatever the checker accepts is placed inside the arena without overlaps."""
    arena = ArenaConfig(width_m=w, height_m=h, scale_with_robots=scale)
    robots = RobotsConfig(count=count, placement=GridPlacement(dx_m=dx, dy_m=dy, columns=columns))
    try:
        check_placement(arena, robots)
    except ValueError:
        return
    poses = initial_poses(arena, robots, np.random.default_rng(0))
    aw, ah = arena.size_for(count)
    r = robots.radius_m
    eps = 1e-9
    assert np.all(poses[:, 0] >= r - eps) and np.all(poses[:, 0] <= aw - r + eps)
    assert np.all(poses[:, 1] >= r - eps) and np.all(poses[:, 1] <= ah - r + eps)
    if count > 1:
        assert _pairwise_min(poses[:, :2]) >= 2 * r - eps


def test_random_placement_keeps_clearance_from_robots_and_walls():
    arena = ArenaConfig(scale_with_robots=True)
    robots = RobotsConfig(count=300, placement=RandomPlacement(clearance_m=0.02))
    poses = initial_poses(arena, robots, np.random.default_rng(1))
    w, h = arena.size_for(300)
    m = robots.radius_m + 0.02
    assert np.all((poses[:, 0] >= m) & (poses[:, 0] <= w - m))
    assert np.all((poses[:, 1] >= m) & (poses[:, 1] <= h - m))
    assert _pairwise_min(poses[:, :2]) >= 2 * robots.radius_m + 0.02
    assert np.all((poses[:, 2] >= -math.pi) & (poses[:, 2] < math.pi))
    # Uniform-ish: every quadrant of the arena is used.
    q = (poses[:, 0] > w / 2).astype(int) * 2 + (poses[:, 1] > h / 2)
    assert np.bincount(q, minlength=4).min() > 300 / 4 * 0.6


def test_random_placement_is_deterministic_per_seed():
    robots = RobotsConfig(count=20, placement=RandomPlacement())
    a = initial_poses(ArenaConfig(), robots, np.random.default_rng(3))
    b = initial_poses(ArenaConfig(), robots, np.random.default_rng(3))
    c = initial_poses(ArenaConfig(), robots, np.random.default_rng(4))
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


def test_random_placement_dense_but_allowed_still_fits():
    # 40% of the arena covered by clearance discs: the checker allows it, and sampling manages it.
    arena = ArenaConfig(width_m=1.71, height_m=1.42)
    r, c = 0.058, 0.005
    count = int(0.4 * 1.71 * 1.42 / (math.pi * (r + c) ** 2))
    robots = RobotsConfig(count=count, placement=RandomPlacement(clearance_m=c))
    check_placement(arena, robots)
    poses = initial_poses(arena, robots, np.random.default_rng(0))
    assert _pairwise_min(poses[:, :2]) >= 2 * r + c


def test_random_placement_that_cannot_fit_raises_a_clear_error():
    arena = ArenaConfig(width_m=1.0, height_m=1.0)
    robots = RobotsConfig(count=40, placement=RandomPlacement(clearance_m=0.0, max_tries=3))
    check_placement(arena, robots)  # allowed by area, but 3 tries per robot are not enough
    with pytest.raises(ValueError, match="could not fit robot .* after 3 tries"):
        initial_poses(arena, robots, np.random.default_rng(0))


def test_explicit_poses_are_used_as_given_with_wrapped_headings():
    poses_in = [Pose(x_m=0.2, y_m=0.3, theta_rad=0.5), Pose(x_m=1.0, y_m=1.1, theta_rad=4.0)]
    robots = RobotsConfig(count=2, placement=ExplicitPlacement(poses=poses_in))
    poses = initial_poses(ArenaConfig(), robots, np.random.default_rng(0))
    np.testing.assert_allclose(poses[:, :2], [[0.2, 0.3], [1.0, 1.1]])
    np.testing.assert_allclose(poses[:, 2], [0.5, 4.0 - 2 * math.pi])


def test_grid_layout_is_the_one_the_checker_and_the_placement_use():
    """The authors' 4 x 2 block from the shared geometry, and a rejected grid's numbers in the error."""
    from syncsbc.core.geometry import grid_layout

    grid = grid_layout(8, 1.71, 0.058, 0.38, 0.7)
    assert (grid.columns, grid.rows) == (4, 2)
    assert grid.extent_m(0.058) == pytest.approx((3 * 0.38 + 0.116, 0.7 + 0.116))
    placed = initial_poses(ArenaConfig(), RobotsConfig(), np.random.default_rng(0))[:, :2]
    np.testing.assert_array_equal(placed, grid.centres(1.71, 1.42))
    wide = RobotsConfig(count=8, placement=GridPlacement(columns=8))
    need_w, _ = grid_layout(8, 1.71, 0.058, 0.38, 0.7, columns=8).extent_m(0.058)
    with pytest.raises(ValueError, match=f"needs {need_w:.3f} m x"):
        check_placement(ArenaConfig(), wide)


def test_wrap_angle_range():
    a = wrap_angle(np.array([-math.pi, math.pi, 3 * math.pi, -7.0, 0.0]))
    assert np.all((a >= -math.pi) & (a < math.pi))
    np.testing.assert_allclose(np.cos(a), np.cos([-math.pi, math.pi, 3 * math.pi, -7.0, 0.0]), atol=1e-12)


def test_default_scenario_places_its_robots():
    sc = Scenario()
    poses = initial_poses(sc.arena, sc.robots, np.random.default_rng(sc.seed))
    assert poses.shape == (sc.robots.count, 3)
