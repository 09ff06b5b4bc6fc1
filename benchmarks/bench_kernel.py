"""Whole-simulation throughput: real-time factor of physics-only runs (``syncsbc.simulate`` runs the
kernel alone for them; ``syncsbc.sim.kernel.Kernel`` is timed directly).

Each case runs the kernel end to end (physics, batched sensing, control, metrics, recording) on a
known controller, in an arena that keeps the 8-robot area per robot, and reports simulated seconds
per wall second (and per CPU second: the cores are shared) as the median of repeated runs. The
baseline measured in the same run is the bare world loop (``World.step`` + ``TofSensor.read`` for
the robots due), so ``x world`` says what the kernel adds on top of physics and sensing.

    python benchmarks/bench_kernel.py [--quick] [--json PATH]

Cases: 8 robots (D1), 100 robots (D1), 100 robots aggregating (A1: a pile-up), 1000 robots (D1).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time

import numpy as np

import syncsbc
from syncsbc.sim.kernel import Kernel

CASES = [
    ("8 robots, dispersal", 8, "D1", 60.0),
    ("100 robots, dispersal", 100, "D1", 20.0),
    ("100 robots, aggregation pile-up", 100, "A1", 20.0),
    ("1000 robots, dispersal", 1000, "D1", 4.0),
]


def scenario(n: int, controller: str, duration_s: float):
    place = "{kind: grid}" if n == 8 else "{kind: random}"
    return syncsbc.load_scenario(
        "scenarios/examples/dispersal-d1.yaml",
        overrides=[
            f"robots.count={n}", f"robots.placement={place}", "arena.scale_with_robots=true",
            f"behavior.schedule.0.controller={controller}", f"duration_s={duration_s}", "output.tof_stream=false",
        ],
    )


def time_kernel(sc) -> tuple[float, float]:
    sim = Kernel(sc)
    w0, c0 = time.perf_counter(), time.process_time()
    sim.run()
    return time.perf_counter() - w0, time.process_time() - c0


def time_world(sc) -> tuple[float, float]:
    """The bare world loop over the same simulated span: step + sensor reads at their rate."""
    sim = Kernel(sc)
    dt = sc.physics.dt_s
    ticks = int(round(sc.duration_s / dt))
    period = 1.0 / sc.sensor.rate_hz
    next_read = sim.next_read_s.copy()
    v = np.full(sim.n, 0.05)
    w = np.zeros(sim.n)
    w0, c0 = time.perf_counter(), time.process_time()
    for k in range(ticks):
        t1 = (k + 1) * dt
        due = np.flatnonzero(next_read < t1)
        if due.size:
            sim.sensor.read(due)
            next_read[due] += period
        sim.world.set_commands(v, w)
        sim.world.step()
    return time.perf_counter() - w0, time.process_time() - c0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter runs, 2 repeats")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", help="write results here")
    args = ap.parse_args()
    repeats = 2 if args.quick else args.repeats
    load_start = os.getloadavg()[0]
    rows = []
    print(f"{'case':34} {'RTF wall':>9} {'RTF cpu':>9} {'world RTF':>10} {'x world':>8}")
    for label, n, ctrl, dur in CASES:
        sc = scenario(n, ctrl, dur / 4 if args.quick else dur)
        kern = [time_kernel(sc) for _ in range(repeats)]
        world = [time_world(sc) for _ in range(repeats)]
        kw = statistics.median(k[0] for k in kern)
        kc = statistics.median(k[1] for k in kern)
        ww = statistics.median(x[0] for x in world)
        row = {
            "case": label, "robots": n, "controller": ctrl, "simulated_s": sc.duration_s,
            "rtf_wall": sc.duration_s / kw, "rtf_cpu": sc.duration_s / kc, "world_rtf_wall": sc.duration_s / ww,
            "kernel_over_world": kw / ww,
        }
        rows.append(row)
        print(f"{label:34} {row['rtf_wall']:9.1f} {row['rtf_cpu']:9.1f} {row['world_rtf_wall']:10.1f} {row['kernel_over_world']:8.2f}")
    load_end = os.getloadavg()[0]
    print(f"medians of {repeats} runs; {os.cpu_count()} CPUs, load {load_start:.1f} at start, {load_end:.1f} at end")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"load_avg_1min_start": load_start, "load_avg_1min_end": load_end, "results": rows}, fh, indent=2)


if __name__ == "__main__":
    main()
