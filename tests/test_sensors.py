"""The time-of-flight sensor: geometry against hand-computed scenes and pymunk, and the noise model."""

import math

import numpy as np
import pytest

from syncsbc.scenario.world import ArenaConfig, PhysicsConfig, RandomPlacement, RobotsConfig, SensorConfig
from syncsbc.sim import sensors as sensors_mod
from syncsbc.sim.placement import initial_poses
from syncsbc.sim.sensors import TofSensor
from syncsbc.sim.world import World

R = RobotsConfig().radius_m  # 0.058 m
W, H = ArenaConfig().width_m, ArenaConfig().height_m  # 1.71 m x 1.42 m


def world_of(poses, arena=None):
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    n = len(poses)
    rngs = [np.random.default_rng(i) for i in range(n)]
    return World(arena or ArenaConfig(), RobotsConfig(count=n), PhysicsConfig(), poses, rngs)


def sensor_of(world, backend="numpy", seed=0, **cfg):
    rngs = [np.random.default_rng([seed, i]) for i in range(world.n)]
    return TofSensor(SensorConfig(**cfg), world, rngs, backend=backend)


def random_scene(n, seed, scale=True):
    arena = ArenaConfig(scale_with_robots=scale)
    robots = RobotsConfig(count=n, placement=RandomPlacement(clearance_m=0.0))
    poses = initial_poses(arena, robots, np.random.default_rng(seed))
    return World(arena, robots, PhysicsConfig(), poses, [np.random.default_rng(i) for i in range(n)])


BACKENDS = ["compiled", "numpy", "pymunk"]


@pytest.mark.parametrize("backend", BACKENDS)
def test_reads_the_wall_straight_ahead(backend):
    world = world_of([(0.5, 0.71, 0.0)])
    d, hit = sensor_of(world, backend).true_distances([0])
    assert d[0] == pytest.approx(W - 0.5 - R, abs=1e-9)  # measured from the front edge
    assert hit[0] == -1


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("y", [0.3, 0.71, 1.1])
@pytest.mark.parametrize("heading", [0.0, -0.0])
def test_axis_aligned_ray_off_the_mid_line_reads_the_wall_ahead(backend, y, heading):
    # A ray component of exactly +-0 has no wall face ahead along that axis, wherever the robot sits.
    world = world_of([(0.5, y, heading)])
    d, hit = sensor_of(world, backend).true_distances([0])
    assert d[0] == pytest.approx(W - 0.5 - R, abs=1e-9)
    assert hit[0] == -1


@pytest.mark.parametrize("backend", BACKENDS)
def test_reads_the_robot_ahead_from_body_edge_to_body_edge(backend):
    world = world_of([(0.5, 0.7, 0.0), (1.0, 0.7, 0.0)])
    d, hit = sensor_of(world, backend).true_distances([0, 1])
    assert d[0] == pytest.approx(0.5 - 2 * R, abs=1e-9)
    assert hit.tolist() == [1, -1]
    assert d[1] == pytest.approx(W - 1.0 - R, abs=1e-9)


@pytest.mark.parametrize("backend", BACKENDS)
def test_off_axis_robot_is_seen_only_by_the_cone(backend):
    # A robot 0.6 m ahead and 0.1 m to the side: the axis ray misses it, the +12.5 degree ray does not.
    world = world_of([(0.4, 0.5, 0.0), (1.0, 0.6, 0.0)])
    single = sensor_of(world, backend, rays=1).true_distances([0])
    assert single[1][0] == -1
    assert single[0][0] == pytest.approx(W - 0.4 - R, abs=1e-9)
    d, hit = sensor_of(world, backend, rays=5, fov_deg=25.0).true_distances([0])
    assert hit[0] == 1
    # Analytic entry distance of the +12.5 degree ray into the circle.
    a = math.radians(12.5)
    o = np.array([0.4 + R, 0.5])
    u = np.array([math.cos(a), math.sin(a)])
    c = np.array([1.0, 0.6]) - o
    b = c @ u
    assert d[0] == pytest.approx(b - math.sqrt(b * b - (c @ c - R * R)), abs=1e-9)


@pytest.mark.parametrize("backend", BACKENDS)
def test_nothing_in_range_reads_exactly_range(backend):
    world = world_of([(0.85, 0.71, 1.0)])
    sensor = sensor_of(world, backend, range_m=0.3, noise_frac=0.05)
    d, hit = sensor.true_distances([0])
    assert d[0] == 0.3 and hit[0] == -1
    assert sensor.read([0])[0] == 0.3  # and noise does not move an empty reading


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("fov", [0.0, 25.0, 170.0])
def test_a_robot_never_sees_itself(backend, fov):
    for theta in np.linspace(-math.pi, math.pi, 17):
        world = world_of([(0.85, 0.71, theta)])
        d, hit = sensor_of(world, backend, rays=9, fov_deg=fov).true_distances([0])
        assert d[0] > 0.5 and hit[0] == -1


def test_touching_robot_ahead_reads_zero():
    world = world_of([(0.5, 0.7, 0.0), (0.5 + 2 * R, 0.7, 0.0)])
    d, hit = sensor_of(world).true_distances([0])
    assert d[0] == pytest.approx(0.0, abs=1e-9) and hit[0] == 1
    # Overlapping by a little (a fresh contact): the sensor is inside the other body and reads 0.
    world = world_of([(0.5, 0.7, 0.0), (0.5 + 2 * R - 0.002, 0.7, 0.0)])
    d, hit = sensor_of(world).true_distances([0])
    assert d[0] == 0.0 and hit[0] == 1


def test_sensor_beyond_the_wall_face_reads_zero():
    world = world_of([(W - R + 0.0005, 0.7, 0.0)])
    d, hit = sensor_of(world).true_distances([0])
    assert d[0] == 0.0 and hit[0] == -1


def test_subset_reads_follow_the_requested_order():
    world = random_scene(20, seed=1)
    sensor = sensor_of(world)
    d_all, h_all = sensor.true_distances(np.arange(20))
    d, h = sensor.true_distances(np.array([7, 2, 19]))
    np.testing.assert_array_equal(d, d_all[[7, 2, 19]])
    np.testing.assert_array_equal(h, h_all[[7, 2, 19]])
    assert sensor.read(np.array([], dtype=int)).shape == (0,)


@pytest.mark.parametrize("n", [3, 40, 150])
def test_reads_within_a_tick_share_its_geometry_and_see_the_next_one(n):
    world = random_scene(n, seed=4)
    sensor = sensor_of(world)
    together = sensor_of(world).true_distances(np.arange(n))
    first, rest = sensor.true_distances(np.arange(0, n, 2)), sensor.true_distances(np.arange(1, n, 2))
    np.testing.assert_array_equal(first[0], together[0][0::2])
    np.testing.assert_array_equal(rest[1], together[1][1::2])
    world.set_commands(np.full(n, 0.2), np.zeros(n))
    for _ in range(10):
        world.step()
    moved = sensor.true_distances(np.arange(n))
    np.testing.assert_array_equal(moved[0], sensor_of(world).true_distances(np.arange(n))[0])
    assert not np.array_equal(moved[0], together[0])


def _compare_backends(world, cfg, robots=None):
    idx = np.arange(world.n) if robots is None else robots
    d_np, h_np = sensor_of(world, "numpy", **cfg).true_distances(idx)
    d_pm, h_pm = sensor_of(world, "pymunk", **cfg).true_distances(idx)
    np.testing.assert_allclose(d_np, d_pm, rtol=0, atol=1e-6)
    same = h_np == h_pm
    # Two bodies at the same distance (within 1e-6 m) may be reported either way.
    assert np.all(same | (np.abs(d_np - d_pm) < 1e-6))
    assert same.mean() > 0.99
    return h_np


@pytest.mark.parametrize(
    "n, cfg",
    [
        (5, {}),
        (8, {"rays": 1, "fov_deg": 0.0}),
        (30, {"rays": 9, "fov_deg": 60.0}),
        (60, {"rays": 2, "fov_deg": 10.0}),
        (200, {}),
        (200, {"rays": 3, "fov_deg": 120.0, "range_m": 1.0}),
        (400, {"rays": 1}),
    ],
)
def test_numpy_backend_equals_pymunk_queries_on_random_scenes(n, cfg):
    """Every path (dense, cone, cKDTree, chosen by swarm size) matches pymunk to 1e-6 m."""
    assert 8 * 8 <= sensors_mod.DENSE_MAX_PAIRS < 60 * 60 and 60 < sensors_mod.KDTREE_MIN_ROBOTS <= 200
    seen = 0
    for seed in range(3):
        hits = _compare_backends(random_scene(n, seed), cfg)
        seen += (hits >= 0).sum()
    assert seen > 0  # the scenes do contain robots in view, not only walls


def _driven_scene(n, seconds, pile):
    world = random_scene(n, seed=7)
    centre = np.array([world.width_m / 2, world.height_m / 2])
    rng = np.random.default_rng(3)
    for k in range(round(seconds / world.dt_s)):
        if pile:
            p, th = world.positions(), world.headings()
            err = (np.arctan2(centre[1] - p[:, 1], centre[0] - p[:, 0]) - th + math.pi) % (2 * math.pi) - math.pi
            world.set_commands(np.full(n, 0.15), 4.0 * err)
        elif k % 25 == 0:
            world.set_commands(rng.uniform(-0.2, 0.2, n), rng.uniform(-2, 2, n))
        world.step()
    return world


#: (DENSE_MAX_PAIRS, KDTREE_MIN_ROBOTS) selecting each path of the numpy backend.
PATHS = {"dense": (10**9, 10**9), "cone": (0, 10**9), "cKDTree": (0, 0)}


def use_path(monkeypatch, path):
    dense, kd = PATHS[path]
    monkeypatch.setattr(sensors_mod, "DENSE_MAX_PAIRS", dense)
    monkeypatch.setattr(sensors_mod, "KDTREE_MIN_ROBOTS", kd)


@pytest.fixture(scope="module")
def driven_scenes():
    return {False: _driven_scene(100, 5.0, pile=False), True: _driven_scene(100, 20.0, pile=True)}


@pytest.mark.parametrize("path", PATHS)
@pytest.mark.parametrize("pile", [False, True])
def test_numpy_backend_equals_pymunk_in_driven_and_jammed_scenes(pile, path, driven_scenes, monkeypatch):
    use_path(monkeypatch, path)
    world = driven_scenes[pile]
    sensor = sensor_of(world)
    org = sensor.origins(np.arange(world.n))
    p = world.positions()
    gap = np.sqrt(((org[:, None, :] - p[None, :, :]) ** 2).sum(axis=2)) - world.radius_m
    gap[np.arange(world.n), np.arange(world.n)] = np.inf
    # pymunk ignores a body its query starts inside (numpy reads 0 there): compare the other sensors.
    clear = np.flatnonzero(gap.min(axis=1) > 1e-9)
    assert clear.size > world.n // 2
    hits = _compare_backends(world, {}, clear)
    if pile:
        assert (hits >= 0).mean() > 0.8  # in a pile nearly every sensor looks at a neighbour


@pytest.mark.parametrize("path", ["cone", "cKDTree"])
@pytest.mark.parametrize("pile", [False, True])
def test_pruned_paths_equal_the_dense_one_exactly(pile, path, driven_scenes, monkeypatch):
    """Pruning only skips work: every path computes the same numbers for the pairs it keeps."""
    world = driven_scenes[pile]
    idx = np.arange(0, world.n, 2)
    use_path(monkeypatch, "dense")
    dense = sensor_of(world).true_distances(idx)
    use_path(monkeypatch, path)
    pruned = sensor_of(world).true_distances(idx)
    np.testing.assert_array_equal(pruned[0], dense[0])
    np.testing.assert_array_equal(pruned[1], dense[1])


def test_pruning_certificate_does_not_stop_at_the_nearest_neighbours(monkeypatch):
    """The robot in view is only the 7th nearest to the sensor, and the wall is near too.

    The 6 nearest (the robot itself and a ring behind and beside it) are all out of view, so the
    first stage must not settle on the wall: a farther robot could still be nearer than the wall.
    """
    use_path(monkeypatch, "cKDTree")
    monkeypatch.setattr(sensors_mod, "KNN", 6)
    sensor_x = W - 0.3  # the wall is 0.3 m ahead
    a = (sensor_x - R, 0.7)
    ring = [(a[0] + 0.16 * math.cos(p), a[1] + 0.16 * math.sin(p)) for p in np.radians([90, 135, 180, 225, 270])]
    b = (sensor_x + 0.24, 0.7)  # 0.24 m from the sensor: farther than every ring robot (<= 0.218 m)
    world = world_of([(*a, 0.0), *[(x, y, 0.0) for x, y in ring], (*b, 0.0)])
    d, hit = sensor_of(world).true_distances([0])
    assert hit[0] == 6
    assert d[0] == pytest.approx(0.24 - R, abs=1e-9)


def test_noise_is_distance_proportional_and_unbiased():
    world = world_of([(0.5, 0.71, 0.0), (0.5, 0.3, 0.0)])
    sensor = sensor_of(world, noise_frac=0.05, quantum_m=0.0)
    true = sensor.true_distances([0])[0][0]
    x = np.array([sensor.read([0])[0] for _ in range(3000)])
    assert x.mean() == pytest.approx(true, abs=4 * 0.05 * true / math.sqrt(3000))
    assert x.std() == pytest.approx(0.05 * true, rel=0.08)


def test_quantisation_dropout_and_clipping():
    world = world_of([(0.5, 0.71, 0.0)])
    sensor = sensor_of(world, noise_frac=0.6, quantum_m=0.001, dropout_p=0.2, range_m=2.0)
    x = np.array([sensor.read([0])[0] for _ in range(4000)])
    assert np.all((x >= 0.0) & (x <= 2.0))
    np.testing.assert_allclose(x / 0.001, np.round(x / 0.001), atol=1e-6)
    # Lost samples read range_m; with 60 % noise some genuine readings also clip to range_m.
    p_clip = float(np.mean(np.clip(1.152 * (1 + 0.6 * np.random.default_rng(0).standard_normal(200000)), 0, 2) >= 2.0))
    assert np.mean(x == 2.0) == pytest.approx(0.2 + 0.8 * p_clip, abs=0.03)
    assert np.mean(x == 0.0) > 0.0  # large negative noise clips at 0


def test_read_can_say_which_robot_each_reading_saw():
    world = world_of([(0.4, 0.7, 0.0), (0.9, 0.7, 0.0), (0.4, 0.3, 0.0)])
    sensor = sensor_of(world, noise_frac=0.01, dropout_p=0.3)
    seen = []
    for _ in range(400):
        d, hit = sensor.read([0, 2], return_hit=True)
        assert hit[1] == -1  # robot 2 looks at the wall
        seen.append((d[0], hit[0]))
    d0, h0 = np.array(seen).T
    assert set(h0) == {1, -1}
    np.testing.assert_array_equal(h0 == -1, d0 == 2.0)  # lost samples read range_m and saw nothing
    assert np.mean(h0 == -1) == pytest.approx(0.3, abs=0.08)


def test_noiseless_read_equals_true_distance_quantised():
    world = random_scene(30, seed=2)
    sensor = sensor_of(world, noise_frac=0.0, quantum_m=0.001)
    d = sensor.true_distances(np.arange(30))[0]
    np.testing.assert_allclose(sensor.read(np.arange(30)), np.minimum(np.round(d / 0.001) * 0.001, 2.0))


def test_each_robot_has_its_own_noise_stream():
    cfg = {"noise_frac": 0.05, "dropout_p": 0.1}
    small = world_of([(0.4, 0.3, 0.0), (0.4, 0.8, 0.0)])
    large = world_of([(0.4, 0.3, 0.0), (0.4, 0.8, 0.0), (0.4, 1.2, math.pi)])
    a, b = sensor_of(small, **cfg), sensor_of(large, **cfg)
    # Robot 0 alone, and robot 0 read together with others in varying order: the same samples.
    ra = [a.read([0])[0] for _ in range(600)]
    rb = []
    for k in range(600):
        order = [2, 0, 1] if k % 2 else [0]
        rb.append(b.read(order)[order.index(0)])
    np.testing.assert_array_equal(ra, rb)
    c = sensor_of(small, seed=1, **cfg)
    assert not np.array_equal(ra, [c.read([0])[0] for _ in range(600)])


def test_same_seeds_same_readings():
    def readings():
        world = random_scene(40, seed=5)
        sensor = sensor_of(world, noise_frac=0.02, dropout_p=0.05)
        rng = np.random.default_rng(1)
        out = []
        for _ in range(50):
            world.set_commands(rng.uniform(-0.1, 0.1, 40), rng.uniform(-1, 1, 40))
            world.step()
            out.append(sensor.read(np.arange(40)))
        return np.array(out)

    np.testing.assert_array_equal(readings(), readings())


def test_bad_arguments_are_rejected():
    world = world_of([(0.5, 0.5, 0.0)])
    with pytest.raises(ValueError, match="Generator"):
        TofSensor(SensorConfig(), world, [])
    with pytest.raises(ValueError, match="backend"):
        TofSensor(SensorConfig(), world, [np.random.default_rng(0)], backend="raycast")
