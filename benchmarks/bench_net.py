"""Benchmark of the broadcast medium: delivered messages per wall-clock second, as a ratio to a bare
SimPy pattern timed in the same run.

Every case runs the same sender processes (one per robot, broadcasting periodically with a seeded
phase) twice: once through ``Medium`` (journal included), once through the bare pattern: for each
robot of a precomputed neighbour list, skip it with probability 0.1 and otherwise create one
``env.timeout(delay)`` with a callback that counts; no geometry, no journal, the same block-buffered
draws. The receiver callback only counts. Repeats are interleaved and medians reported.

Positions come as the simulator's world hands them out: a new array each physics tick (the medium is
told so, ``snapshots=True``), in the moving cases. The bare pattern schedules one event per copy in every case, so for the per-copy latency case it is
the bare one-event-per-copy pattern the issue names, and for the per-transmission cases a stricter
baseline than one event per message.

Time is the thread's CPU time (``time.thread_time``), not wall time, so that other processes on a
shared machine do not move the ratio much; cache effects of a busy machine remain. Each timed run
starts after a full garbage collection, so that neither side pays for the other's garbage.

    python benchmarks/bench_net.py            # all cases, 5 repeats
    python benchmarks/bench_net.py --quick    # short runs, 3 repeats

Each case prints whether it meets the target ratio of 1.0 (issue 16) or by how much it falls short, and
the run starts by printing the machine's load average.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import statistics
import tempfile
import time
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import simpy

from syncsbc.core.rng import RandomStreams
from syncsbc.measure.messages import summarize
from syncsbc.net.draws import Draws
from syncsbc.net.graph import hearing_digraph
from syncsbc.net.journal import MessageJournal
from syncsbc.net.medium import Medium
from syncsbc.protocols.base import Message
from syncsbc.scenario.faults import FaultsConfig
from syncsbc.scenario.network import NetworkConfig

RADIUS_M = 0.8
LOSS_P = 0.1
MEAN_LATENCY_S = 0.05
TICK_S = 0.02
TARGET = 1.0  #: the ratio every case should reach (issue 16)


@dataclass(frozen=True)
class Beacon(Message):
    kind: ClassVar[str] = "beacon"
    seq: int = 0

    def size_bytes(self) -> int:
        return self.HEADER_BYTES + 8


@dataclass
class Case:
    name: str
    n: int
    rate_hz: float
    sim_s: float
    network: dict
    moving: bool = False
    degree: float = 6.0


def scene(n: int, degree: float, seed: int = 0) -> np.ndarray:
    """Uniform random positions in a square sized for about ``degree`` neighbours within RADIUS_M."""
    side = float(np.sqrt(n * np.pi * RADIUS_M**2 / degree))
    if n <= 8:
        side = 1.6
    return np.random.default_rng(seed).uniform(0.0, side, (n, 2))


def run(case: Case, use_medium: bool) -> tuple[int, float, MessageJournal | None]:
    """(delivered copies, CPU seconds, journal) of one run of ``case``."""
    env = simpy.Environment()
    now_pos = [scene(case.n, case.degree)]
    count = [0]
    journal = None
    if case.moving:
        # Each robot circles its start point (radius 0.2 m, 0.05 m/s), so the density stays put.
        base = now_pos[0].copy()
        phase = np.random.default_rng(1).uniform(0, 2 * np.pi, case.n)
        omega = 0.05 / 0.2

        def physics():
            while True:
                yield env.timeout(TICK_S)
                angle = phase + omega * env.now
                pos = np.empty_like(base)  # a new array each tick, as World.positions hands out
                pos[:, 0] = base[:, 0] + 0.2 * np.cos(angle)
                pos[:, 1] = base[:, 1] + 0.2 * np.sin(angle)
                now_pos[0] = pos

        env.process(physics())
    if use_medium:
        journal = MessageJournal()
        cfg = NetworkConfig.model_validate({"radius_m": RADIUS_M, **case.network})

        def deliver(receiver, message):
            count[0] += 1

        medium = Medium(env, cfg, FaultsConfig(), RandomStreams(0), case.n, lambda: now_pos[0], deliver, journal,
                        snapshots=True)
        send = medium.broadcast
    else:
        nbrs = [sorted(hearing_digraph(now_pos[0], RADIUS_M).successors(i)) for i in range(case.n)]
        u = Draws(np.random.default_rng(1))
        d = Draws(np.random.default_rng(2), lambda rng, k: rng.exponential(MEAN_LATENCY_S, k))

        def counted(event):
            count[0] += 1

        def send(i, message):
            nb = nbrs[i]
            for _, uu, dd in zip(nb, u.take(len(nb)), d.take(len(nb))):
                if uu >= LOSS_P:
                    env.timeout(dd).callbacks.append(counted)

    phases = np.random.default_rng(5).random(case.n) / case.rate_hz
    period = 1.0 / case.rate_hz

    def robot(i):
        yield env.timeout(float(phases[i]))
        seq = 0
        while True:
            send(i, Beacon(sender=i, seq=seq))
            seq += 1
            yield env.timeout(period)

    for i in range(case.n):
        env.process(robot(i))
    gc.collect()
    t0 = time.thread_time()
    env.run(case.sim_s)
    return count[0], time.thread_time() - t0, journal


def cases(quick: bool) -> list[Case]:
    k = 0.25 if quick else 1.0
    lossy = {"loss": {"model": "bernoulli", "p": LOSS_P}}
    exp_tx = {"latency": {"model": "exponential", "mean_s": MEAN_LATENCY_S, "per": "transmission"}, **lossy}
    exp_copy = {"latency": {"model": "exponential", "mean_s": MEAN_LATENCY_S, "per": "copy"}, **lossy}
    capacity = {**exp_tx, "capacity": {"bitrate_bps": 250_000, "queue_limit": 4, "collisions": True}}
    return [
        Case("8 robots, latency per transmission", 8, 10.0, 2000 * k, exp_tx),
        Case("100 robots, latency per transmission", 100, 2.0, 200 * k, exp_tx),
        Case("100 robots, latency per copy", 100, 2.0, 200 * k, exp_copy),
        Case("100 robots moving, latency per transmission", 100, 2.0, 200 * k, exp_tx, moving=True),
        Case("100 robots, queues + collisions", 100, 2.0, 200 * k, capacity),
        Case("1000 robots at 2 Hz, 60 s", 1000, 2.0, 60.0 * (0.5 if quick else 1.0), exp_tx, moving=True),
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter runs, 3 repeats")
    ap.add_argument("--repeats", type=int, default=None)
    ap.add_argument("--json", default=None, help="also write the results to this JSON file")
    args = ap.parse_args()
    repeats = args.repeats or (3 if args.quick else 5)
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; {repeats} repeats", flush=True)
    # Untimed: the first moving broadcast of a process loads the compiled range test (numba, about 0.5 s),
    # which a simulator run has paid already (its world is compiled too).
    run(Case("warm-up", 20, 2.0, 2.0, cases(True)[-1].network, moving=True), use_medium=True)
    results = []
    for case in cases(args.quick):
        bare, med, ratios, summary_times = [], [], [], []
        summary = None
        for _ in range(repeats):
            nb, tb, _ = run(case, use_medium=False)
            nm, tm, journal = run(case, use_medium=True)
            bare.append(nb / tb)
            med.append(nm / tm)
            ratios.append((nm / tm) / (nb / tb))
            t0 = time.thread_time()
            summary = summarize(journal.columns(), case.sim_s, case.n)
            summary_times.append(time.thread_time() - t0)
        rows = len(journal)
        summary_s = statistics.median(summary_times)
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.thread_time()
            journal.write_csv(f"{tmp}/messages.csv")
            csv_s = time.thread_time() - t0
        row = {
            "case": case.name,
            "robots": case.n,
            "sim_s": case.sim_s,
            "delivered": summary["delivered"],
            "journal_rows": rows,
            "bare_per_s": statistics.median(bare),
            "medium_per_s": statistics.median(med),
            "ratio": statistics.median(ratios),
            "ratio_min": min(ratios),
            "ratio_max": max(ratios),
            "medium_cpu_s": summary["delivered"] / statistics.median(med),
            "summary_s": summary_s,
            "csv_s": csv_s,
        }
        row["verdict"] = "met" if row["ratio"] >= TARGET else f"short by {TARGET - row['ratio']:.2f}"
        results.append(row)
        print(
            f"{case.name:46s} delivered {row['delivered']:>8d}  bare {row['bare_per_s']:>9.0f}/s  "
            f"medium {row['medium_per_s']:>9.0f}/s  ratio {row['ratio']:.2f} "
            f"[{row['ratio_min']:.2f}-{row['ratio_max']:.2f}]  medium cpu {row['medium_cpu_s']:.2f} s  "
            f"summary {summary_s:.2f} s  csv {csv_s:.2f} s  target {TARGET:.1f}: {row['verdict']}",
            flush=True,
        )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"repeats": repeats, "results": results}, fh, indent=2)


if __name__ == "__main__":
    main()
