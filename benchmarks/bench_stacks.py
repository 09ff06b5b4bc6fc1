"""Protocol-stack CPU time, per-robot stacks against the bank-backed ones (syncsbc.protocols.vector).

1. Stacks alone: one harness run per swarm size records every robot's events (random positions in an
   arena scaled to the 8-robot density, 0.8 m radius: about 6 neighbours each; 10% loss, exponential
   delay, boots within 0.5 s, a prediction every 1.4 s); each robot's events are then replayed into
   fresh stacks, per-robot (``make_stack``) and bank-backed (``vector_factory``), timed in CPU seconds
   (``protocol.handle`` only), interleaved, medians of the repeats. Reported: stack CPU seconds per
   simulated second, and bank / per-robot.
2. The loop: ``scenarios/examples/robots-1000.yaml`` (ESB + oracle, 60 s unless shortened, under
   ``--rules``), run with ``SYNCSBC_STACKS=per-robot`` and with the default, interleaved; CPU seconds of
   ``Simulation.run``.

Both parts print the load average; ratios are taken within this run.

    python benchmarks/bench_stacks.py [--repeats N] [--sizes 8,100,1000] [--stacks esb,esi|all]
                                      [--rules ours|authors] [--loop-s S] [--loop-repeats K] [--json PATH]
    python benchmarks/bench_stacks.py --quick   # every stack with a twin, 100 and 1000 robots, no loop

``--stacks all`` is every stack ``vector_factory`` has a twin for under ``--rules`` (seven under each
rule set); ``--rules authors`` times the authors' variants (``protocol.rules: authors``).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path

import numpy as np

from syncsbc.protocols.registry import DEFAULT_RULES, RULES, make_stack, stacks_for
from syncsbc.protocols.vector import vector_factory
from syncsbc.testing import Harness, noisy_predictions
from syncsbc.testing.graphs import StaticGraph

M = 3
ROOT = Path(__file__).resolve().parents[1]


def geometric_graph(n: int, seed: int = 0, radius_m: float = 0.8) -> StaticGraph:
    """Robots at uniform random positions in the 1.71 m x 1.42 m arena scaled by sqrt(n / 8)."""
    scale = max(1.0, (n / 8) ** 0.5)
    xy = np.random.default_rng(seed).uniform(0.0, 1.0, (n, 2)) * [1.71 * scale, 1.42 * scale]
    d2 = ((xy[:, None, :] - xy[None, :, :]) ** 2).sum(-1)
    a, b = np.nonzero(np.triu(d2 <= radius_m**2, 1))
    return StaticGraph(n, tuple(zip(a.tolist(), b.tolist())))


def record(config: dict, n: int, horizon_s: float) -> list[list]:
    robots = [make_stack(config, i, M) for i in range(n)]
    starts = np.random.default_rng(1).uniform(0.0, 0.5, n).tolist()
    h = Harness(robots, geometric_graph(n), predictions=noisy_predictions(1, M), prediction_period_s=1.4,
                loss=0.1, delay_s=0.002, jitter_s=0.05, start_s=starts, record_events=True)
    return h.run(horizon_s).events


def replay(factory, logs) -> float:
    robots = [factory(i) for i in range(len(logs))]
    c0 = time.process_time()
    for robot, log in zip(robots, logs):
        handle = robot.handle
        for t, event in log:
            handle(t, event)
    return time.process_time() - c0


def twinned(rules: str = DEFAULT_RULES) -> list[str]:
    """The built-in stacks of ``rules`` that have a bank-backed twin."""
    return [name for name in stacks_for(rules) if vector_factory({"stack": name, "rules": rules}, 2, M) is not None]


def stacks_alone(stack: str, n: int, horizon_s: float, repeats: int, rules: str = DEFAULT_RULES) -> dict:
    config = {"stack": stack, "rules": rules}
    logs = record(config, n, horizon_s)
    per_robot, bank = [], []
    for _ in range(repeats):
        per_robot.append(replay(lambda r: make_stack(config, r, M), logs))
        bank.append(replay(vector_factory(config, n, M), logs))
    p, b = statistics.median(per_robot), statistics.median(bank)
    return {"stack": stack, "rules": rules, "robots": n, "sim_s": horizon_s, "events": sum(map(len, logs)),
            "per_robot_cpu_per_sim_s": p / horizon_s, "bank_cpu_per_sim_s": b / horizon_s, "bank_over_per_robot": b / p}


def loop_cpu(mode: str, duration_s: float, rules: str = DEFAULT_RULES) -> float:
    import syncsbc
    from syncsbc.pipeline.simulation import Simulation

    os.environ["SYNCSBC_STACKS"] = mode
    path = ROOT / "scenarios/examples/robots-1000.yaml"
    scenario = syncsbc.load_scenario(path, overrides=[f"duration_s={duration_s}", f"protocol.rules={rules}"])
    sim = Simulation(scenario)
    c0 = time.process_time()
    sim.run()
    return time.process_time() - c0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--sizes", default="8,100,1000")
    ap.add_argument("--stacks", default="esb,esi")
    ap.add_argument("--rules", default=DEFAULT_RULES, choices=RULES, help="the rule set of the stacks timed")
    ap.add_argument("--loop-s", type=float, default=60.0, help="simulated seconds of the 1000-robot run (0: skip)")
    ap.add_argument("--loop-repeats", type=int, default=2, help="1000-robot runs per implementation")
    ap.add_argument("--json", help="write results here")
    ap.add_argument("--quick", action="store_true",
                    help="every twinned stack at 100 and 1000 robots (15 / 5 simulated s), 3 repeats, no loop")
    args = ap.parse_args()
    if args.quick:
        args.stacks, args.sizes, args.repeats, args.loop_s = "all", "100,1000", 3, 0.0
    stacks = twinned(args.rules) if args.stacks == "all" else args.stacks.split(",")
    out: dict = {"load_before": os.getloadavg(), "stacks": [], "loop": None}
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f}")
    print(f"{'stack':19} {'robots':>6} {'events':>8} {'per-robot cpu/sim s':>20} {'bank cpu/sim s':>15} "
          f"{'bank/per-robot':>15}")
    for stack in stacks:
        for n in (int(s) for s in args.sizes.split(",")):
            horizon = (30.0 if n <= 100 else 10.0) / (2 if args.quick else 1)
            row = stacks_alone(stack, n, horizon, args.repeats, args.rules)
            out["stacks"].append(row)
            label = stack if args.rules == DEFAULT_RULES else f"{args.rules}:{stack}"
            print(f"{label:19} {n:6d} {row['events']:8d} {row['per_robot_cpu_per_sim_s']:20.4f} "
                  f"{row['bank_cpu_per_sim_s']:15.4f} {row['bank_over_per_robot']:15.2f}", flush=True)
    if args.loop_s > 0:
        runs: dict[str, list[float]] = {"per-robot": [], "auto": []}
        for _ in range(args.loop_repeats):
            for mode in runs:
                runs[mode].append(loop_cpu(mode, args.loop_s, args.rules))
        p, b = statistics.median(runs["per-robot"]), statistics.median(runs["auto"])
        out["loop"] = {"scenario": "robots-1000", "rules": args.rules, "sim_s": args.loop_s, "per_robot_cpu_s": p,
                       "bank_cpu_s": b, "bank_over_per_robot": b / p}
        print(f"robots-1000 ({args.loop_s:g} s, rules {args.rules}): Simulation.run CPU per-robot {p:.2f} s, "
              f"bank {b:.2f} s, bank/per-robot {b / p:.3f}")
    out["load_after"] = os.getloadavg()
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f}")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
