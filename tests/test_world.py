"""The pymunk world: unicycle motion, drive limits, contacts, walls, determinism, actuation noise."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from syncsbc.scenario.world import (
    ActuationNoise,
    ArenaConfig,
    PhysicsConfig,
    RandomPlacement,
    RobotsConfig,
)
from syncsbc.sim.placement import initial_poses
from syncsbc.sim.world import COLLISION_SLOP_M, World, limit_commands

#: Largest overlap between bodies (or a body and a wall) accepted anywhere, metres. pymunk moves bodies
#: before it detects contacts, so a fresh contact can overlap by up to the closing distance of one tick
#: (two robots head-on at 0.2 m/s, 50 Hz: 8 mm) before the solver pushes the bodies apart.
OVERLAP_TOL_M = 2 * RobotsConfig().max_speed_mps * PhysicsConfig().dt_s + 0.001
#: Largest overlap accepted in a settled jam, metres: pushing never squeezes bodies into each other.
JAM_TOL_M = 0.001


def make_world(poses, robots=None, arena=None, physics=None, seed=0, **kw):
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    robots = robots or RobotsConfig(count=len(poses))
    rngs = [np.random.default_rng([seed, i]) for i in range(robots.count)]
    return World(arena or ArenaConfig(), robots, physics or PhysicsConfig(), poses, rngs, **kw)


def random_world(n, seed=0, scale=True, **robot_kw):
    arena = ArenaConfig(scale_with_robots=scale)
    robots = RobotsConfig(count=n, placement=RandomPlacement(), **robot_kw)
    poses = initial_poses(arena, robots, np.random.default_rng(seed))
    return make_world(poses, robots=robots, arena=arena, seed=seed)


def run(world, v, w, seconds):
    world.set_commands(np.broadcast_to(v, world.n), np.broadcast_to(w, world.n))
    for _ in range(round(seconds / world.dt_s)):
        world.step()


def worst_overlap(world):
    """(largest robot-robot overlap, largest wall penetration), metres (negative: a gap)."""
    p, r = world.positions(), world.radius_m
    d = np.sqrt(((p[:, None, :] - p[None, :, :]) ** 2).sum(axis=2))
    np.fill_diagonal(d, np.inf)
    robots = 2 * r - d.min() if world.n > 1 else -np.inf
    wall = max(
        (r - p[:, 0]).max(),
        (p[:, 0] + r - world.width_m).max(),
        (r - p[:, 1]).max(),
        (p[:, 1] + r - world.height_m).max(),
    )
    return robots, wall


def test_forward_command_moves_at_that_speed_along_the_heading():
    world = make_world([(0.5, 0.7, 0.3)])
    run(world, 0.1, 0.0, 0.5)  # the drive reaches speed within a few ticks
    start = world.positions()[0].copy()
    run(world, 0.1, 0.0, 1.0)
    np.testing.assert_allclose(world.positions()[0] - start, 0.1 * np.array([math.cos(0.3), math.sin(0.3)]), atol=1e-6)
    np.testing.assert_allclose(world.velocities()[0], 0.1 * np.array([math.cos(0.3), math.sin(0.3)]), atol=1e-9)
    assert world.headings()[0] == pytest.approx(0.3, abs=1e-9)
    assert world.omegas()[0] == pytest.approx(0.0, abs=1e-9)


def test_start_from_rest_is_force_limited():
    robots = RobotsConfig(count=1)
    world = make_world([(0.5, 0.7, 0.0)], robots=robots)
    run(world, 0.2, 0.0, world.dt_s)
    # One tick of max_force on the mass: dv = F dt / m, well below the commanded 0.2 m/s.
    assert world.velocities()[0, 0] == pytest.approx(robots.max_force_n * world.dt_s / robots.mass_kg, rel=1e-6)


def test_turning_command_turns_at_omega_and_headings_wrap():
    world = make_world([(0.8, 0.7, 3.0)])
    run(world, 0.0, 1.5, 0.5)
    start = world.headings()[0]
    run(world, 0.0, 1.5, 1.0)
    assert world.omegas()[0] == pytest.approx(1.5, abs=1e-9)
    assert (world.headings()[0] - start) % (2 * math.pi) == pytest.approx(1.5, abs=1e-6)
    assert -math.pi <= world.headings()[0] < math.pi
    np.testing.assert_allclose(world.positions()[0], [0.8, 0.7], atol=1e-9)  # turning in place


def test_arc_command_follows_the_unicycle_circle():
    # v = 0.1 m/s, omega = 1 rad/s: a circle of radius 0.1 m, closed after 2 pi seconds.
    world = make_world([(0.8, 0.7, 0.0)])
    run(world, 0.1, 1.0, 0.5)
    p0, th0 = world.positions()[0].copy(), world.headings()[0]
    centre = p0 + 0.1 * np.array([-math.sin(th0), math.cos(th0)])
    radii = []
    for _ in range(round(2 * math.pi / world.dt_s)):
        world.step()
        radii.append(np.linalg.norm(world.positions()[0] - centre))
    np.testing.assert_allclose(radii, 0.1, atol=2e-4)
    assert np.linalg.norm(world.positions()[0] - p0) < 0.01


def test_wheel_and_omega_limits_keep_the_turning_radius():
    robots = RobotsConfig()
    half = robots.wheel_track_m / 2
    v, w = limit_commands(np.array([0.3, 0.1, 0.0, 0.05, -0.3]), np.array([0.0, 8.0, 10.0, 1.0, -2.0]), robots)
    assert v[0] == pytest.approx(0.2) and w[0] == 0.0
    assert max(abs(v[1] - w[1] * half), abs(v[1] + w[1] * half)) == pytest.approx(0.2)
    assert v[1] / w[1] == pytest.approx(0.1 / 8.0)
    assert w[2] == pytest.approx(0.2 / half)  # spinning in place: the wheel limit binds before 8 rad/s
    assert (v[3], w[3]) == (0.05, 1.0)  # within limits: unchanged
    assert v[4] / w[4] == pytest.approx(0.15) and abs(v[4]) + abs(w[4]) * half == pytest.approx(0.2)
    slow = RobotsConfig(max_omega_radps=2.0)
    v, w = limit_commands(np.array([0.01]), np.array([3.0]), slow)
    assert w[0] == pytest.approx(2.0) and v[0] == pytest.approx(0.01 * 2.0 / 3.0)


@settings(max_examples=200, deadline=None)
@given(v=st.floats(-5, 5), w=st.floats(-50, 50), vmax=st.floats(0.01, 1), wmax=st.floats(0.1, 20))
def test_limited_commands_never_exceed_either_limit(v, w, vmax, wmax):
    robots = RobotsConfig(max_speed_mps=vmax, max_omega_radps=wmax)
    lv, lw = limit_commands(np.array([v]), np.array([w]), robots)
    half = robots.wheel_track_m / 2
    assert abs(lv[0] - lw[0] * half) <= vmax * (1 + 1e-12) and abs(lv[0] + lw[0] * half) <= vmax * (1 + 1e-12)
    assert abs(lw[0]) <= wmax * (1 + 1e-12)
    assert lv[0] * w == pytest.approx(lw[0] * v, abs=1e-12)  # same turning radius
    assert abs(lv[0]) <= abs(v) and abs(lw[0]) <= abs(w)


def test_world_applies_the_limited_command():
    world = make_world([(0.3, 0.7, 0.0)])
    world.set_commands(np.array([0.5]), np.array([0.0]))
    v, w = world.commanded()
    assert v[0] == pytest.approx(0.2) and w[0] == 0.0
    run(world, 0.5, 0.0, 1.0)
    assert world.velocities()[0, 0] == pytest.approx(0.2, abs=1e-9)


def test_robot_driven_into_a_wall_stops_at_the_wall():
    world = make_world([(1.2, 0.7, 0.0)])
    run(world, 0.2, 0.0, 10.0)
    x = world.positions()[0, 0]
    assert world.width_m - world.radius_m - COLLISION_SLOP_M * 2 <= x <= world.width_m - world.radius_m + 1e-3
    assert abs(world.velocities()[0, 0]) < 1e-3


def test_fast_robot_into_a_corner_does_not_tunnel():
    robots = RobotsConfig(count=1, max_speed_mps=2.0, max_force_n=50.0)
    world = make_world([(0.5, 0.5, math.pi / 4)], robots=robots)
    for _ in range(300):
        run(world, 2.0, 0.0, world.dt_s)
        p = world.positions()[0]
        assert world.radius_m - OVERLAP_TOL_M < p[0] < world.width_m - world.radius_m + OVERLAP_TOL_M
        assert world.radius_m - OVERLAP_TOL_M < p[1] < world.height_m - world.radius_m + OVERLAP_TOL_M


def test_step_too_long_for_the_speed_is_rejected():
    robots = RobotsConfig(count=1, max_speed_mps=5.0)
    with pytest.raises(ValueError, match="tunnel"):
        make_world([(0.5, 0.5, 0.0)], robots=robots, physics=PhysicsConfig(dt_s=0.02))


def test_head_on_robots_stop_instead_of_passing_through():
    world = make_world([(0.5, 0.7, 0.0), (1.2, 0.7, math.pi)])
    run(world, 0.2, 0.0, 5.0)
    a, b = world.positions()
    assert a[0] < b[0]
    assert np.linalg.norm(b - a) >= 2 * world.radius_m - OVERLAP_TOL_M


def test_long_random_driving_keeps_robots_apart_and_inside():
    world = random_world(30, seed=2)
    rng = np.random.default_rng(7)
    worst = (-np.inf, -np.inf)
    for k in range(3000):  # 60 s
        if k % 25 == 0:
            world.set_commands(rng.uniform(-0.2, 0.2, world.n), rng.uniform(-3, 3, world.n))
        world.step()
        if k % 10 == 0:
            o = worst_overlap(world)
            worst = (max(worst[0], o[0]), max(worst[1], o[1]))
    assert worst[0] < OVERLAP_TOL_M and worst[1] < OVERLAP_TOL_M
    assert np.all(np.isfinite(world.positions()))


def test_aggregation_pile_up_of_100_robots():
    world = random_world(100, seed=3)
    centre = np.array([world.width_m / 2, world.height_m / 2])
    spread0 = np.linalg.norm(world.positions() - centre, axis=1).mean()
    worst = (-np.inf, -np.inf)
    for k in range(1500):  # 30 s, everyone steering at the centre
        p, th = world.positions(), world.headings()
        err = (np.arctan2(centre[1] - p[:, 1], centre[0] - p[:, 0]) - th + math.pi) % (2 * math.pi) - math.pi
        world.set_commands(np.full(world.n, 0.15), 4.0 * err)
        world.step()
        if k % 10 == 0:
            o = worst_overlap(world)
            worst = (max(worst[0], o[0]), max(worst[1], o[1]))
    spread = np.linalg.norm(world.positions() - centre, axis=1)
    assert spread.mean() < 0.3 * spread0  # they did pile up
    # 100 discs of radius 0.058 m pack within about 0.7 m of the centre; nobody was squeezed out or through.
    assert spread.max() < 0.9
    assert worst[0] < OVERLAP_TOL_M and worst[1] < OVERLAP_TOL_M
    # The pile is jammed: the drive stalls instead of being forced through, and bodies barely overlap.
    assert np.median(np.linalg.norm(world.velocities(), axis=1)) < 0.05
    assert max(worst_overlap(world)) < JAM_TOL_M


def test_same_inputs_give_the_same_trajectories():
    noise = ActuationNoise(linear_std_mps=0.01, angular_std_radps=0.1)
    arena = ArenaConfig(scale_with_robots=True)
    robots = RobotsConfig(count=12, placement=RandomPlacement(), actuation_noise=noise)
    poses = initial_poses(arena, robots, np.random.default_rng(4))

    def trajectory(use_batch):
        rngs = [np.random.default_rng([1, i]) for i in range(12)]
        world = World(arena, robots, PhysicsConfig(), poses, rngs, use_batch=use_batch)
        commands = np.random.default_rng(9)
        out = []
        for k in range(400):
            if k % 5 == 0:
                world.set_commands(commands.uniform(-0.1, 0.1, 12), commands.uniform(-2, 2, 12))
            world.step()
            out.append(np.column_stack([world.positions(), world.headings(), world.velocities(), world.omegas()]))
        return np.array(out)

    a, b = trajectory(None), trajectory(None)
    np.testing.assert_array_equal(a, b)
    assert np.ptp(a[:, :, 0]) > 0.05  # they did move
    # The per-body fallback (pymunk without the batch API) computes the same world.
    np.testing.assert_allclose(trajectory(False), a, atol=1e-9)


def test_actuation_noise_is_per_robot_and_has_the_configured_spread():
    noise = ActuationNoise(linear_std_mps=0.01, angular_std_radps=0.2)

    def commanded(n, calls):
        robots = RobotsConfig(count=n, actuation_noise=noise)
        poses = [(0.2 + 0.3 * i, 0.3, 0.0) for i in range(n)]
        world = make_world(poses, robots=robots, arena=ArenaConfig(width_m=3.0), seed=11)
        v = np.full(n, 0.05)
        v[-1] = 0.0  # the last robot is stopped
        w = np.where(v > 0, 0.5, 0.0)
        rows = []
        for _ in range(calls):
            world.set_commands(v, w)
            rows.append(np.column_stack(world.commanded()))
        return np.array(rows)  # (calls, n, 2)

    three, four = commanded(3, 600), commanded(4, 600)
    np.testing.assert_array_equal(three[:, :2], four[:, :2])  # adding a robot shifts nobody's noise
    assert np.std(three[:, 0, 0] - 0.05) == pytest.approx(0.01, rel=0.15)
    assert np.std(three[:, 0, 1] - 0.5) == pytest.approx(0.2, rel=0.15)
    assert not np.allclose(three[:, 0], three[:, 1])  # robots draw from different streams
    np.testing.assert_array_equal(three[:, 2], 0.0)  # a stopped drive does not jitter


def test_reads_have_the_documented_shapes_and_the_arena_size():
    arena = ArenaConfig(scale_with_robots=True)
    world = random_world(32, seed=5)
    assert (world.width_m, world.height_m) == pytest.approx(arena.size_for(32))
    assert world.positions().shape == (32, 2) and world.velocities().shape == (32, 2)
    assert world.headings().shape == (32,) and world.omegas().shape == (32,)
    assert world.heading_vectors().shape == (32, 2)
    np.testing.assert_allclose(np.linalg.norm(world.heading_vectors(), axis=1), 1.0)
    assert len(world.space.bodies) == 64  # a robot body and a control body each


def test_bad_inputs_are_rejected():
    with pytest.raises(ValueError, match="shape"):
        make_world(np.zeros((2, 3)), robots=RobotsConfig(count=3))
    with pytest.raises(ValueError, match="Generator"):
        World(ArenaConfig(), RobotsConfig(count=1), PhysicsConfig(), np.array([[0.5, 0.5, 0.0]]), [])
    world = make_world([(0.5, 0.5, 0.0)])
    with pytest.raises(ValueError, match="shape"):
        world.set_commands(np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match="finite"):
        world.set_commands(np.array([np.nan]), np.zeros(1))


def test_batch_row_mapping_survives_irregular_layouts_and_extra_bodies(monkeypatch):
    import pymunk

    from syncsbc.sim import world as world_mod

    def trajectory(tweak=None):
        world = random_world(10, seed=6)
        if tweak:
            tweak(world)
        rng = np.random.default_rng(2)
        out = []
        for k in range(150):
            if k % 10 == 0:
                world.set_commands(rng.uniform(-0.2, 0.2, 10), rng.uniform(-2, 2, 10))
            world.step()
            out.append(np.column_stack([world.positions(), world.headings(), world.velocities()]))
        return np.array(out)

    reference = trajectory()

    def add_body(world):  # someone adds a body to the space: the batch record order changes
        extra = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        extra.position = (-1.0, -1.0)
        world.space.add(extra)

    np.testing.assert_array_equal(trajectory(add_body), reference)

    def add_mover(world):  # a body of someone else's keeps the velocity it was given
        mover = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        mover.position = (-5.0, -5.0)
        mover.velocity = (0.3, -0.1)
        world.space.add(mover)
        world.mover = mover

    world = random_world(4, seed=6)
    add_mover(world)
    for _ in range(50):
        world.step()
    assert tuple(world.mover.velocity) == pytest.approx((0.3, -0.1))
    assert tuple(world.mover.position) == pytest.approx((-5.0 + 0.3, -5.0 - 0.1))
    assert world_mod._as_index([1, 3, 5]) == slice(1, 6, 2)
    assert isinstance(world_mod._as_index([0, 3, 4]), np.ndarray)
    monkeypatch.setattr(world_mod, "_as_index", lambda rows: np.array(rows, dtype=np.intp))
    np.testing.assert_array_equal(trajectory(), reference)


def test_compiled_transfers_match_numpy_arithmetic():
    """The compiled read-back's headings are numpy's cos / sin of the angle, bit for bit, and the compiled
    limit check agrees with the numpy one, NaN and infinity included."""
    from syncsbc.sim import world as world_mod
    from syncsbc.sim import world_compiled

    world = random_world(30, seed=9)
    rng = np.random.default_rng(4)
    for _ in range(40):
        world.set_commands(rng.uniform(-0.2, 0.2, 30), rng.uniform(-3, 3, 30))
        world.step()
        angle = world._state[:, 0]
        np.testing.assert_array_equal(world.heading_vectors(), np.column_stack([np.cos(angle), np.sin(angle)]))
    angles = np.random.default_rng(1).uniform(-2000.0, 2000.0, 20000)
    state, head = np.zeros((angles.size, 6)), np.zeros((angles.size, 2))
    flat = np.zeros((angles.size, 6))
    flat[:, 0] = angles
    ids = np.arange(angles.size, dtype=np.uintp)
    assert world_compiled.read_state(ids, ids, flat, np.arange(angles.size), np.arange(6), state, head)
    assert not world_compiled.read_state(ids, ids[::-1].copy(), flat, np.arange(6), np.arange(6), state, head)
    np.testing.assert_array_equal(head[:, 0], np.cos(angles))
    np.testing.assert_array_equal(head[:, 1], np.sin(angles))
    limits = (0.2, 3.0, 0.05)
    for v, w in [([0.1, 0.2], [0.0, 0.0]), ([0.2], [0.1]), ([np.nan], [0.0]), ([0.0], [np.inf]), ([-0.1], [-3.0])]:
        v, w = np.array(v, dtype=float), np.array(w, dtype=float)
        assert world_compiled.within_limits(v, w, *limits) == world_mod._within_limits(v, w, *limits)
