"""The compiled ToF backend returns the numpy backend's numbers bit for bit (its grid only skips work)."""

import math

import numpy as np
import pytest

from syncsbc.scenario.world import ArenaConfig, PhysicsConfig, RandomPlacement, RobotsConfig, SensorConfig
from syncsbc.sim import tof_compiled
from syncsbc.sim.placement import initial_poses
from syncsbc.sim.sensors import TofSensor
from syncsbc.sim.world import World


def scene(n, seed, seconds=0.0, pile=False):
    arena = ArenaConfig(scale_with_robots=True)
    robots = RobotsConfig(count=n, placement=RandomPlacement(clearance_m=0.0))
    poses = initial_poses(arena, robots, np.random.default_rng(seed))
    world = World(arena, robots, PhysicsConfig(), poses, [np.random.default_rng(i) for i in range(n)])
    centre = np.array([world.width_m / 2, world.height_m / 2])
    rng = np.random.default_rng(seed + 1)
    for k in range(round(seconds / world.dt_s)):
        if pile:  # everyone drives at the centre: sensors end up touching and inside neighbours
            p, th = world.positions(), world.headings()
            err = (np.arctan2(centre[1] - p[:, 1], centre[0] - p[:, 0]) - th + math.pi) % (2 * math.pi) - math.pi
            world.set_commands(np.full(n, 0.15), 4.0 * err)
        elif k % 25 == 0:
            world.set_commands(rng.uniform(-0.2, 0.2, n), rng.uniform(-2, 2, n))
        world.step()
    return world


def sensors(world, **cfg):
    def make(backend):
        rngs = [np.random.default_rng([5, i]) for i in range(world.n)]
        return TofSensor(SensorConfig(**cfg), world, rngs, backend=backend)

    return make("numpy"), make("compiled")


def assert_same_bits(a, b):
    assert a.dtype == b.dtype and a.shape == b.shape
    np.testing.assert_array_equal(a.view(np.int64), b.view(np.int64))


@pytest.mark.parametrize(
    "n, seconds, pile, cfg",
    [
        (8, 3.0, False, {}),
        (12, 0.0, False, {"rays": 1, "fov_deg": 0.0}),
        (30, 3.0, False, {"rays": 9, "fov_deg": 60.0}),
        (60, 3.0, False, {"rays": 2, "fov_deg": 10.0}),  # just above GRID_MIN_ROBOTS: the grid
        (100, 20.0, True, {}),  # a pile: the cKDTree path against the grid, sensors inside bodies
        (200, 2.0, False, {"rays": 3, "fov_deg": 120.0, "range_m": 1.0}),
    ],
)
def test_compiled_distances_and_hits_equal_the_numpy_backend(n, seconds, pile, cfg):
    assert 12 < tof_compiled.GRID_MIN_ROBOTS < 60
    world = scene(n, seed=n, seconds=seconds, pile=pile)
    ref, comp = sensors(world, **cfg)
    for idx in (np.arange(0, n, 3), np.arange(n)):
        d0, h0 = ref.true_distances(idx)
        d1, h1 = comp.true_distances(idx)
        assert_same_bits(d0, d1)
        np.testing.assert_array_equal(h0, h1)
    assert (h0 >= 0).any()  # robots in view (all sensors), not walls only
    if pile:
        assert (d0 == 0).any()  # some sensor starts inside a neighbour


@pytest.mark.parametrize("cfg", [{"noise_frac": 0.05, "dropout_p": 0.1, "quantum_m": 0.001}, {"quantum_m": 0.0}])
def test_compiled_readings_follow_the_same_noise_streams(cfg):
    """Noise, dropout, clipping and quantisation as the numpy backend, over blocks of draws (refills)."""
    n = 70
    world = scene(n, seed=3, seconds=1.0)
    ref, comp = sensors(world, **cfg)
    rng = np.random.default_rng(0)
    for tick in range(300):
        idx = np.flatnonzero(rng.random(n) < 0.5)
        a, ha = ref.read(idx, return_hit=True)
        b, hb = comp.read(idx, return_hit=True)
        assert_same_bits(a, b)
        np.testing.assert_array_equal(ha, hb)
        if tick % 50 == 0:
            world.set_commands(rng.uniform(-0.2, 0.2, n), rng.uniform(-2, 2, n))
        world.step()


def test_grid_and_every_robot_agree_on_a_large_swarm():
    """The grid (cells of any size) finds the nearest body that testing every robot finds."""
    world = scene(400, seed=11, seconds=1.0)
    comp = sensors(world)[1]
    idx = np.arange(world.n)
    hvec = world.heading_vectors()
    u = comp._rot @ hvec.T
    geom = list(comp._geom)
    results = []
    for cell in (0.0, 0.07, 0.5, 3.0):
        geom[-1] = cell
        dist, hit = np.zeros(world.n), np.zeros(world.n, dtype=np.intp)
        tof_compiled.true_distances(idx, world.positions(), hvec, u, *geom, dist, hit)
        results.append((dist, hit))
    for dist, hit in results[1:]:
        assert_same_bits(dist, results[0][0])
        np.testing.assert_array_equal(hit, results[0][1])
