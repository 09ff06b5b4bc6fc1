"""Benchmark of peak memory against simulated time: in-memory rows versus rows streamed to the run directory.

Each point is one fresh process that runs the scenario for a given duration, writes its run directory and
reports its peak resident set size (``ru_maxrss``). With rows held in memory the peak grows with the run;
streamed (``simulate(..., out_dir=..., stream=True)``, ``syncsbc run --stream``) it should stay flat. The
slope between the shortest and the longest run (MiB per simulated second) projects the peak of a
``--target-s`` run, compared with ``--target-mib``.

With ``--sweep`` each point is one run as a sweep worker executes it (``syncsbc.experiments.sweep.run_spec``
on a spec expanded from the scenario, keeping only its record): ``stream`` sets the threshold
``syncsbc.pipeline.stream.AUTO_STREAM_BYTES`` to 0, so the run streams to a scratch directory whatever its
length, ``memory`` to infinity, as sweeps ran before they streamed. The records of the two modes at each
duration are compared (less the wall-clock fields and the code version).

    python benchmarks/bench_memory.py                    # robots-1000, 10 / 20 / 40 s
    python benchmarks/bench_memory.py --quick            # 200 robots, 4 / 8 / 16 s
    python benchmarks/bench_memory.py --durations 520 --modes stream   # the full target run (long)
    python benchmarks/bench_memory.py --sweep --durations 24           # one sweep run of 24 s, both modes
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "examples" / "robots-1000.yaml"

CHILD = r"""
import json, resource, sys, tempfile, time
import syncsbc
from syncsbc.pipeline.simulation import simulate
scenario_file, duration, mode, robots = sys.argv[1], float(sys.argv[2]), sys.argv[3], int(sys.argv[4])
overrides = [f"duration_s={duration:g}"] + ([f"robots.count={robots}"] if robots else [])
sc = syncsbc.load_scenario(scenario_file, overrides=overrides)
with tempfile.TemporaryDirectory() as out:
    t0 = time.perf_counter()
    result = simulate(sc, out_dir=out, stream=(mode == "stream"))
    result.write(out)
    wall = time.perf_counter() - t0
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"peak_mib": peak, "wall_s": wall}))
"""

SWEEP_CHILD = r"""
import hashlib, json, math, resource, sys, time
from pathlib import Path
from syncsbc.experiments.sweep import SweepFile, deterministic, expand, run_spec
from syncsbc.pipeline import stream
scenario_file, duration, mode, robots = Path(sys.argv[1]), float(sys.argv[2]), sys.argv[3], int(sys.argv[4])
stream.AUTO_STREAM_BYTES = 0 if mode == "stream" else math.inf
settings = {"duration_s": duration} | ({"robots.count": robots} if robots else {})
(spec,) = expand(SweepFile.model_validate({"scenario": scenario_file.name, "set": settings}), scenario_file.parent)
t0 = time.perf_counter()
record = run_spec(spec)
wall = time.perf_counter() - t0
if "error" in record:
    sys.exit(record["traceback"])
kept = dict(record, summary=deterministic(record["summary"]))
for volatile in ("wall_time_s", "code_version"):  # the code may be committed to between two points
    kept.pop(volatile)
digest = hashlib.sha256(json.dumps(kept, sort_keys=True).encode()).hexdigest()[:12]
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"peak_mib": peak, "wall_s": wall, "record_sha": digest}))
"""


def measure(scenario: Path, duration_s: float, mode: str, robots: int, sweep: bool = False) -> dict:
    """Peak RSS (MiB) and wall time (s) of one run in a fresh process (``sweep``: as a sweep worker runs it,
    with a digest of its record, ``record_sha``)."""
    out = subprocess.run(
        [sys.executable, "-c", SWEEP_CHILD if sweep else CHILD, str(scenario), str(duration_s), mode, str(robots)],
        check=True, capture_output=True, text=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="200 robots, 4 / 8 / 16 s")
    ap.add_argument("--scenario", type=Path, default=SCENARIO)
    ap.add_argument("--robots", type=int, default=None, help="override robots.count")
    ap.add_argument("--durations", type=float, nargs="+", default=None, help="simulated seconds per point")
    ap.add_argument("--modes", nargs="+", default=["memory", "stream"], choices=["memory", "stream"])
    ap.add_argument("--target-s", type=float, default=520.0, help="projected run length, s")
    ap.add_argument("--target-mib", type=float, default=1024.0, help="peak memory target, MiB")
    ap.add_argument("--sweep", action="store_true", help="run as a sweep worker does (run_spec), records compared")
    ap.add_argument("--json", default=None, help="also write the results to this JSON file")
    args = ap.parse_args()
    robots = args.robots if args.robots is not None else (200 if args.quick else 0)
    durations = args.durations or ([4.0, 8.0, 16.0] if args.quick else [10.0, 20.0, 40.0])
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; {args.scenario.name}, "
          f"{robots or 'scenario'} robots{', sweep runs' if args.sweep else ''}", flush=True)
    results = []
    digests: dict[float, set[str]] = {}
    for mode in args.modes:
        points = []
        for d in durations:
            m = measure(args.scenario, d, mode, robots, args.sweep)
            if args.sweep:
                digests.setdefault(d, set()).add(m["record_sha"])
            points.append((d, m["peak_mib"]))
            results.append({"mode": mode, "duration_s": d, **m})
            print(f"{mode:7s} {d:7.0f} s  peak {m['peak_mib']:7.1f} MiB  wall {m['wall_s']:7.1f} s", flush=True)
        if len(points) > 1:
            (d0, p0), (d1, p1) = points[0], points[-1]
            slope = (p1 - p0) / (d1 - d0)
            projected = p1 + slope * (args.target_s - d1)
            verdict = "met" if projected <= args.target_mib else f"short by {projected - args.target_mib:.0f} MiB"
            print(f"{mode:7s} slope {slope:+.2f} MiB per simulated s; projected peak at {args.target_s:g} s "
                  f"{projected:.0f} MiB (target {args.target_mib:g} MiB: {verdict})", flush=True)
            results.append({"mode": mode, "slope_mib_per_s": slope, "projected_mib": projected})
    for d, seen in digests.items():
        if len(args.modes) > 1:
            print(f"{d:7.0f} s  records of {' and '.join(args.modes)}: {'equal' if len(seen) == 1 else 'DIFFER'}",
                  flush=True)
    print(f"load average {os.getloadavg()[0]:.2f} at the end", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2), encoding="utf-8")


if __name__ == "__main__":
    main()
