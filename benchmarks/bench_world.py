"""Throughput of the world and its sensors: physics + sensing ticks per second, and real-time factor.

One tick = ``World.set_commands`` + ``World.step`` (50 Hz physics) + ``TofSensor.read`` for the robots whose
22 Hz sample falls due in that tick, with binary-controller commands computed from the readings. Cases:
8, 100, 1000 and 10,000 robots driving a dispersal controller in an arena that keeps the 8-robot area per
robot, and 100 robots jammed into one point (an aggregation pile-up, measured once the pile has formed).
The sensors use the default (compiled) backend.

Every figure is the median of repeated runs; the CPU-time real-time factor beside the wall-clock one
shows what the code costs when other processes share the cores. Baselines measured in the same run, on
the same world:
the bare ``pymunk.Space.step`` (``x bare step``: how much a full tick costs over pymunk alone) and the same
tick with the numpy and the pymunk segment-query sensor backends (``x numpy sensor``, ``x pymunk sensor``:
> 1 means the default backend is faster; not measured at 10,000 robots, where they take seconds). Each
case with a target says whether it is met, or by how much the real-time factor falls short of it.

    python benchmarks/bench_world.py [--quick] [--json PATH] [--sensor-paths]

``--sensor-paths`` also times every path of the numpy sensor backend and the pymunk backend on the same
scenes: the measurement behind the default path choice in ``syncsbc.sim.sensors``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import sys
import time

import numpy as np

from syncsbc.core.rng import RandomStreams
from syncsbc.scenario.world import ArenaConfig, PhysicsConfig, RandomPlacement, RobotsConfig, SensorConfig
from syncsbc.sim.controllers import known_controller
from syncsbc.sim.placement import initial_poses
from syncsbc.sim import sensors as sensors_mod
from syncsbc.sim.sensors import TofSensor
from syncsbc.sim.world import World

PHYSICS_HZ = 50.0
SENSOR_HZ = 22.0
DETECT_M = 1.2  # the authors' rule: robot detected below 2 x 0.6 m


def build(n: int, seed: int = 0) -> tuple[World, SensorConfig, RandomStreams]:
    """A world of n robots placed at random in an arena scaled to the swarm size."""
    streams = RandomStreams(seed)
    arena = ArenaConfig(scale_with_robots=True)
    robots = RobotsConfig(count=n, placement=RandomPlacement())
    poses = initial_poses(arena, robots, streams.generator("placement"))
    physics = PhysicsConfig(dt_s=1.0 / PHYSICS_HZ)
    world = World(arena, robots, physics, poses, [streams.generator("actuation", i) for i in range(n)])
    return world, SensorConfig(rate_hz=SENSOR_HZ), streams


def sensor_for(world: World, cfg: SensorConfig, streams: RandomStreams, backend: str) -> TofSensor:
    return TofSensor(cfg, world, [streams.generator("tof", i) for i in range(world.n)], backend=backend)


class Driver:
    """Per-tick work the kernel will do: due sensor reads at 22 Hz (staggered phases) and commands."""

    def __init__(self, world: World, sensor: TofSensor, mode: str, seed: int = 1):
        self.world, self.sensor, self.mode = world, sensor, mode
        rng = np.random.default_rng(seed)
        self.period = 1.0 / SENSOR_HZ
        self.next_s = rng.uniform(0, self.period, world.n)
        self.t_s = 0.0
        self.tof = np.full(world.n, sensor.range_m)
        self.ctrl = known_controller("D1")
        self.centre = np.array([world.width_m / 2, world.height_m / 2])
        self.reads = 0

    def tick(self) -> None:
        w = self.world
        due = np.flatnonzero(self.next_s <= self.t_s)
        if due.size:
            self.tof[due] = self.sensor.read(due)
            self.next_s[due] += self.period
            self.reads += due.size
        if self.mode == "pileup":  # steer every robot at the arena centre
            p, th = w.positions(), w.headings()
            err = np.arctan2(self.centre[1] - p[:, 1], self.centre[0] - p[:, 0]) - th
            err = (err + math.pi) % (2 * math.pi) - math.pi
            w.set_commands(np.full(w.n, 0.15), 4.0 * err)
        else:
            w.set_commands(*self.ctrl.command(self.tof < DETECT_M))
        w.step()
        self.t_s += w.dt_s


def time_ticks(driver: Driver, ticks: int) -> tuple[float, float]:
    """(wall, CPU) seconds per tick over ``ticks`` ticks."""
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(ticks):
        driver.tick()
    return (time.perf_counter() - t0) / ticks, (time.process_time() - c0) / ticks


def time_bare(world: World, ticks: int) -> float:
    """Wall seconds per bare pymunk step of the same space (commands held)."""
    t0 = time.perf_counter()
    for _ in range(ticks):
        world.space.step(world.dt_s)
    return (time.perf_counter() - t0) / ticks


def run_case(name: str, n: int, mode: str, sim_s: float, repeats: int, warmup_s: float) -> dict:
    world, cfg, streams = build(n)
    driver = Driver(world, sensor_for(world, cfg, streams, "compiled"), mode)
    others = {} if n > BASELINE_MAX_ROBOTS else {
        b: Driver(world, sensor_for(world, cfg, streams, b), mode) for b in ("numpy", "pymunk")
    }
    for _ in range(int(warmup_s * PHYSICS_HZ)):
        driver.tick()
    for other in others.values():
        other.t_s, other.next_s = driver.t_s, driver.next_s.copy()
    ticks = max(5, int(sim_s * PHYSICS_HZ))
    tick_s, cpu_s, bare_s = [], [], []
    other_s: dict[str, list[float]] = {b: [] for b in others}
    for _ in range(repeats):  # interleaved so that load from other processes hits them all alike
        wall, cpu = time_ticks(driver, ticks)
        tick_s.append(wall)
        cpu_s.append(cpu)
        bare_s.append(time_bare(world, ticks))
        for b, other in others.items():
            other_s[b].append(time_ticks(other, max(5, ticks // 4))[0])
    tick, cpu, bare = (statistics.median(x) for x in (tick_s, cpu_s, bare_s))
    npy, pym = (statistics.median(other_s[b]) if b in other_s else math.nan for b in ("numpy", "pymunk"))
    return {
        "case": name,
        "robots": n,
        "ticks_per_s": 1.0 / tick,
        "real_time_factor": world.dt_s / tick,
        "tick_us": tick * 1e6,
        "cpu_real_time_factor": world.dt_s / cpu,
        "bare_step_us": bare * 1e6,
        "x_bare_step": tick / bare,
        "numpy_sensor_tick_us": npy * 1e6,
        "x_numpy_sensor": npy / tick,
        "pymunk_sensor_tick_us": pym * 1e6,
        "x_pymunk_sensor": pym / tick,
        "reads_per_tick": driver.reads / max(1, driver.t_s * PHYSICS_HZ),
        "repeats": repeats,
        "ticks_per_repeat": ticks,
    }


CASES = [  # name, robots, mode, simulated seconds per repeat (full, quick), warm-up seconds
    ("8 robots", 8, "drive", (20.0, 4.0), 2.0),
    ("100 robots", 100, "drive", (10.0, 2.0), 2.0),
    ("1000 robots", 1000, "drive", (2.0, 0.4), 1.0),
    ("10000 robots", 10000, "drive", (1.0, 0.2), 0.2),
    ("100-robot pile-up", 100, "pileup", (10.0, 2.0), 30.0),
]
#: Real-time factors (physics + sensing) to reach on a 2-core machine, leaving the kernel room for its own work.
TARGETS = {"8 robots": 400.0, "100 robots": 100.0, "1000 robots": 25.0, "10000 robots": 1.0}
#: Above this many robots the numpy and pymunk sensor backends are not timed (seconds per tick).
BASELINE_MAX_ROBOTS = 1000


#: Module constants (DENSE_MAX_PAIRS, KDTREE_MIN_ROBOTS) forcing each numpy sensor path.
SENSOR_PATHS = {"dense": (10**9, 10**9), "cone": (0, 10**9), "cKDTree": (0, 0)}
PATH_CASES = [
    (8, "drive"), (32, "drive"), (64, "drive"), (100, "drive"), (100, "pileup"), (200, "drive"), (1000, "drive")
]


def sensor_paths(quick: bool) -> list[dict]:
    """Microseconds per read of 44 % of the robots, for the compiled backend, each numpy path and pymunk.

    Lowest of interleaved repeats (the least disturbed by other processes); the dense and cone paths
    are skipped above 300 robots, where they grow quadratically.
    """
    saved = (sensors_mod.DENSE_MAX_PAIRS, sensors_mod.KDTREE_MIN_ROBOTS)
    rows = []
    try:
        for n, mode in PATH_CASES:
            world, cfg, streams = build(n)
            driver = Driver(world, sensor_for(world, cfg, streams, "numpy"), mode)
            for _ in range(int((30.0 if mode == "pileup" else 2.0) * PHYSICS_HZ)):
                driver.tick()
            idx = np.arange(max(1, round(n * SENSOR_HZ / PHYSICS_HZ)))
            names = ["compiled"] + [p for p in SENSOR_PATHS if n <= 300 or p == "cKDTree"] + ["pymunk"]
            best = dict.fromkeys(names, math.inf)
            number = max(3, (200 if quick else 1000) // n)
            for _ in range(3 if quick else 7):
                for name in names:
                    if name in ("pymunk", "compiled"):
                        sensor = sensor_for(world, cfg, streams, name)
                    else:
                        sensors_mod.DENSE_MAX_PAIRS, sensors_mod.KDTREE_MIN_ROBOTS = SENSOR_PATHS[name]
                        sensor = sensor_for(world, cfg, streams, "numpy")
                    # The geometry itself: true_distances would serve repeats from its per-tick cache.
                    geometry = {"pymunk": sensor._pymunk_distances, "compiled": sensor._compiled_distances}.get(
                        name, sensor._numpy_distances
                    )
                    t0 = time.perf_counter()
                    for _ in range(number):
                        geometry(idx)
                    best[name] = min(best[name], (time.perf_counter() - t0) / number * 1e6)
            rows.append({"robots": n, "scene": mode, "reads": int(idx.size), "us": best})
    finally:
        sensors_mod.DENSE_MAX_PAIRS, sensors_mod.KDTREE_MIN_ROBOTS = saved
    return rows


def _fmt(target: float | None) -> str:
    return "-" if target is None else f"{target:.0f}"


def verdict(rtf: float, target: float | None) -> str:
    """'met', or how far the real-time factor falls short of the target (a percentage of the target)."""
    if target is None:
        return "-"
    return "met" if rtf >= target else f"short {100 * (1 - rtf / target):.0f}%"


def _x(value: float) -> str:
    return f"{value:.2f}" if math.isfinite(value) else "-"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter runs, 3 repeats (a smoke test)")
    ap.add_argument("--json", metavar="PATH", help="also write the results as JSON")
    ap.add_argument("--repeats", type=int, default=None, help="runs per case (default 5, quick 3)")
    ap.add_argument(
        "--sensor-paths", action="store_true", help="also time every sensor path (how the default was chosen)"
    )
    args = ap.parse_args(argv)
    repeats = args.repeats or (3 if args.quick else 5)
    load_start = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    rows = []
    for name, n, mode, (full_s, quick_s), warm in CASES:
        rows.append(run_case(name, n, mode, quick_s if args.quick else full_s, repeats, warm))
        rows[-1]["target_rtf"] = TARGETS.get(name)
        rows[-1]["verdict"] = verdict(rows[-1]["real_time_factor"], TARGETS.get(name))
    head = (
        f"{'case':<20}{'ticks/s':>10}{'x real time':>13}{'(CPU)':>8}{'target':>8}{'':>11}{'tick us':>10}"
        f"{'bare step us':>14}{'x bare step':>13}{'x numpy sensor':>16}{'x pymunk sensor':>17}"
    )
    print(head)
    print("-" * len(head))
    for r in rows:
        print(
            f"{r['case']:<20}{r['ticks_per_s']:>10.0f}{r['real_time_factor']:>13.1f}"
            f"{r['cpu_real_time_factor']:>8.1f}{_fmt(r['target_rtf']):>8}{r['verdict']:>11}"
            f"{r['tick_us']:>10.0f}{r['bare_step_us']:>14.1f}{r['x_bare_step']:>13.1f}"
            f"{_x(r['x_numpy_sensor']):>16}{_x(r['x_pymunk_sensor']):>17}"
        )
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"median of {repeats} runs; 50 Hz physics, 22 Hz sensing; (CPU) = simulated s per CPU s of this process; "
        f"python {platform.python_version()}, {platform.machine()}, {os.cpu_count()} CPUs, "
        f"load {load_start:.1f} at start, {load:.1f} at end"
    )
    paths = sensor_paths(args.quick) if args.sensor_paths else []
    if paths:
        names = ["compiled"] + list(SENSOR_PATHS) + ["pymunk"]
        print()
        print(f"{'sensor read, us':<22}" + "".join(f"{n:>10}" for n in names))
        for p in paths:
            label = f"{p['robots']} {'pile' if p['scene'] == 'pileup' else 'drive'} ({p['reads']} reads)"
            print(f"{label:<22}" + "".join(f"{p['us'][n]:>10.0f}" if n in p["us"] else f"{'-':>10}" for n in names))
        print(f"lowest of interleaved repeats; default: dense up to {sensors_mod.DENSE_MAX_PAIRS} (robot, sensor) "
              f"pairs, cone below {sensors_mod.KDTREE_MIN_ROBOTS} robots, cKDTree above")
    if args.json:
        meta = {
            "python": platform.python_version(),
            "machine": platform.machine(),
            "cpus": os.cpu_count(),
            "load_avg_1min": load,
            "load_avg_1min_start": load_start,
            "quick": args.quick,
            "repeats": repeats,
        }
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({"meta": meta, "results": rows, "sensor_paths": paths}, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
