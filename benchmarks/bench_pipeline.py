"""Benchmark: the whole pipeline (physics, sensing, TCN, ESI, recording) against physics + sensing alone.

At each swarm size the same scenario runs three ways, in this one process: ``physics`` (``protocol.stack:
none``: physics, sensing and recording), ``streaming`` and ``windowed`` (the bundled TCN under each
``classifier.inference`` mode, ESI, the radio, recording). Each run is built, simulated and written to a
scratch directory; the table gives medians over ``--repeats``:

- ``total s``: build + loop + results + writing; ``loop x``: real-time factor of the simulation loop
  (simulated s / wall s); ``steady x``: the loop's factor after ``--steady-s`` (past every robot's first
  600-sample window, which both inference modes compute whole);
- ``loop x (CPU)``: simulated s / the process's CPU s in the loop: on a loaded machine (load average above
  the CPU count) the wall-clock factors measure the other processes too, the CPU-time ones much less;
- ``vs physics``: the pipeline's loop factor / the physics-only one (the issue's "0.5x the physics rate");
- ``inference CPU s``: CPU time inside the classifier: streamed samples / prefix + head (streaming) or
  whole windows (windowed).

8 robots: scenarios/examples/syncsbc-esi.yaml (the README's run); 100 and 1000: robots-1000.yaml (arena
scaled with the swarm) with the bundled TCN and ESI. Load average is printed before and after.

    python benchmarks/bench_pipeline.py                        # 8, 100, 1000 robots
    python benchmarks/bench_pipeline.py --robots 8 --repeats 1 --duration 8=40   # one size, shorter
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = {8: "scenarios/examples/syncsbc-esi.yaml"}
LARGE = "scenarios/examples/robots-1000.yaml"
DURATIONS = {8: 90.0, 100: 50.0, 1000: 34.0}
#: (loop real-time factor of the whole pipeline, of it / physics-only) the issue asks for, per size
TARGETS = {8: (100.0, 0.5), 100: (20.0, None), 1000: (1.0, None)}
MODES = ("physics", "streaming", "windowed")


class _Timer:
    """CPU seconds spent in wrapped methods, by label."""

    def __init__(self):
        self.s: dict[str, float] = {}

    def wrap(self, cls, name: str, label: str) -> None:
        fn = getattr(cls, name)

        def timed(*a, **k):
            t0 = time.process_time()
            try:
                return fn(*a, **k)
            finally:
                self.s[label] = self.s.get(label, 0.0) + time.process_time() - t0

        setattr(cls, name, timed)


def _scenario(robots: int, mode: str, duration_s: float, model: str = "builtin"):
    import syncsbc

    path = ROOT / SCENARIOS.get(robots, LARGE)
    sets = [f"duration_s={duration_s:g}", f"robots.count={robots}"]
    if mode == "physics":
        sets += ["protocol.stack=none"]
    else:
        sets += ["protocol.stack=esi", f"classifier.model={model}", f"classifier.inference={mode}"]
    return syncsbc.load_scenario(path, overrides=sets)


def run_once(robots: int, mode: str, duration_s: float, steady_s: float, timer: _Timer,
             model: str = "builtin") -> dict:
    from syncsbc.pipeline.simulation import Simulation

    sc = _scenario(robots, mode, duration_s, model)
    timer.s.clear()
    stamps: list[tuple[float, float]] = []
    t0 = time.perf_counter()
    sim = Simulation(sc)
    t1 = time.perf_counter()
    c1 = time.process_time()
    result = sim.run(lambda now, _d: stamps.append((now, time.perf_counter())))
    c2 = time.process_time()
    t2 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        result.write(tmp)
    t3 = time.perf_counter()
    loop_s = result.summary.wall_time_s
    after = [(n, w) for n, w in stamps if n >= steady_s]
    steady = (after[-1][0] - after[0][0]) / (after[-1][1] - after[0][1]) if len(after) > 1 else float("nan")
    return {"total_s": t3 - t0, "build_s": t1 - t0, "loop_s": loop_s, "end_s": t3 - t2,
            "loop_x": duration_s / loop_s, "steady_x": steady,
            "cpu_x": duration_s / (c2 - c1), **{k: v for k, v in timer.s.items()}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", default="8,100,1000", help="swarm sizes, comma-separated")
    ap.add_argument("--repeats", type=int, default=3, help="runs per size and mode (medians)")
    ap.add_argument("--duration", action="append", default=[], metavar="N=S",
                    help="simulated seconds at size N (default 8=90, 100=50, 1000=34)")
    ap.add_argument("--steady-s", type=float, default=30.0, help="simulated time after which 'steady x' counts")
    ap.add_argument("--modes", default=",".join(MODES), help="subset of physics,streaming,windowed")
    ap.add_argument("--model", default="builtin", help="classifier.model of the pipeline runs (a checkpoint path)")
    ap.add_argument("--json", action="store_true", help="print the rows as JSON too")
    args = ap.parse_args()

    import torch

    from syncsbc.learn.streaming import StreamingClassifier
    from syncsbc.learn.windows import WindowClassifier

    durations = dict(DURATIONS)
    for item in args.duration:
        n, s = item.split("=")
        durations[int(n)] = float(s)
    timer = _Timer()
    timer.wrap(StreamingClassifier, "_advance", "stream")
    timer.wrap(StreamingClassifier, "_classify", "prefix+head")
    timer.wrap(WindowClassifier, "_classify", "windows")

    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} CPUs; "
          f"torch {torch.__version__} (the pipeline runs it on 1 thread); model {args.model}")
    modes = [m for m in args.modes.split(",") if m]
    rows = []
    for n in [int(x) for x in args.robots.split(",")]:
        d = durations[n]
        _scenario(n, "streaming", d, args.model)  # validate before timing
        per_mode = {}
        for mode in modes:
            runs = [run_once(n, mode, d, args.steady_s, timer, args.model) for _ in range(args.repeats)]
            med = {k: statistics.median(r.get(k, 0.0) for r in runs) for k in runs[0]}
            per_mode[mode] = med
            rows.append({"robots": n, "duration_s": d, "mode": mode, **med})
        print(f"\n{n} robots, {d:g} s simulated, median of {args.repeats}:")
        print("| mode | total s | build s | loop s | end s | loop x | steady x | loop x (CPU) | vs physics | vs physics (CPU) | inference CPU s |")
        print("|---|---|---|---|---|---|---|---|---|---|---|")
        phys = per_mode.get("physics")
        for mode, m in per_mode.items():
            vs = f"{m['loop_x'] / phys['loop_x']:.2f}" if phys and mode != "physics" else ""
            vs_cpu = f"{m['cpu_x'] / phys['cpu_x']:.2f}" if phys and mode != "physics" else ""
            inf = " / ".join(f"{m[k]:.2f}" for k in ("stream", "prefix+head", "windows") if m.get(k))
            print(f"| {mode} | {m['total_s']:.2f} | {m['build_s']:.2f} | {m['loop_s']:.2f} | {m['end_s']:.2f} | "
                  f"{m['loop_x']:.1f} | {m['steady_x']:.1f} | {m['cpu_x']:.1f} | {vs} | {vs_cpu} | {inf} |")
        if "streaming" in per_mode and "windowed" in per_mode:
            s, w = per_mode["streaming"], per_mode["windowed"]
            print(f"streaming / windowed: loop {w['loop_s'] / s['loop_s']:.2f}x faster, steady "
                  f"{s['steady_x'] / w['steady_x']:.2f}x, inference "
                  f"{w.get('windows', 0) / max(1e-9, s.get('stream', 0) + s.get('prefix+head', 0)):.2f}x")
            share = s.get("prefix+head", 0) / max(1e-9, s.get("stream", 0) + s.get("prefix+head", 0))
            print(f"streaming inference: {share:.0%} of it in the recomputed prefix + head")
        goal, rel = TARGETS.get(n, (None, None))
        for key, what in (("loop_x", "wall"), ("cpu_x", "CPU")):
            best = max((per_mode[m] for m in ("streaming", "windowed") if m in per_mode), key=lambda m: m[key],
                       default=None)
            if best is None or goal is None:
                continue
            verdict = "met" if best[key] >= goal else f"short by {goal / best[key]:.1f}x"
            line = f"target >= {goal:g}x real time ({what}): {best[key]:.1f}x, {verdict}"
            if rel is not None and phys:
                r = best[key] / phys[key]
                line += f"; >= {rel:g} of physics-only: {r:.2f}, " + ("met" if r >= rel else f"short by {rel / r:.1f}x")
            print(line)
    print(f"\nload average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    if args.json:
        print(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
