"""Benchmark: a group of runs that differ only in seed, three ways (docs/sweeps.md, "Lockstep").

For each case (scenarios/examples/syncsbc-esi.yaml with the oracle classifier, ``--oracle-s`` simulated
seconds, and with the bundled TCN, ``--tcn-s``: past the TCN's first 600-sample window at 27.3 s) and group
size (``--sizes``, seeds 0..K-1), the same K runs go

- ``sequential``: one after another through ``run_spec`` in this process (what ``syncsbc sweep --workers 1``
  and each ``--workers N`` worker do; imports and the model are loaded before timing, as in a long sweep);
- ``lockstep``: as one group through ``lockstep.run_group`` in this process (``--lockstep K``);
- ``process``: each in a fresh Python process (import, model load, run), one after another (the cost of one
  process per run; in the first repeat only, as it costs seconds per run; ``--no-process`` leaves it out).

The three alternate within each repeat; the table gives medians over ``--repeats`` of the group's CPU
seconds (this process's, or the children's for ``process``) and wall seconds, and each against
``sequential`` of the same repeats. Every lockstep record is checked equal to its sequential twin (less the
wall-clock fields). The load average is printed before and after.

    python benchmarks/bench_sweep.py                          # oracle and TCN, groups of 4 and 8, 3 repeats
    python benchmarks/bench_sweep.py --sizes 2 --repeats 1 --oracle-s 5 --tcn-s 28 --no-process   # a smoke run
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from syncsbc.experiments.lockstep import run_group  # noqa: E402
from syncsbc.experiments.sweep import SweepFile, deterministic, expand, run_spec  # noqa: E402

SCENARIO = "syncsbc-esi.yaml"
MODES = ("sequential", "lockstep", "process")
#: Ratios within 1 +- NOISE count as equal: the spread of repeats on a shared 2-core machine.
NOISE = 0.05

#: What a fresh process runs: one pickled spec from stdin through run_spec.
CHILD = "import pickle, sys; from syncsbc.experiments.sweep import run_spec; run_spec(pickle.load(sys.stdin.buffer))"


def specs(model: str, duration_s: float, size: int):
    sweep = SweepFile.model_validate({"scenario": SCENARIO, "set": {"classifier.model": model, "duration_s": duration_s},
                                      "seeds": size})
    return expand(sweep, ROOT / "scenarios" / "examples")


def children_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def timed(mode: str, group) -> tuple[float, float, list]:
    """(CPU s, wall s, records) of running ``group`` one way."""
    if mode == "process":
        cpu0, wall0 = children_cpu(), time.perf_counter()
        for spec in group:
            subprocess.run([sys.executable, "-c", CHILD], input=pickle.dumps(spec), check=True, cwd=ROOT)
        return children_cpu() - cpu0, time.perf_counter() - wall0, []
    cpu0, wall0 = time.process_time(), time.perf_counter()
    records = [run_spec(s) for s in group] if mode == "sequential" else run_group(group)
    return time.process_time() - cpu0, time.perf_counter() - wall0, records


def same(a: list, b: list) -> bool:
    return [(r["id"], deterministic(r["summary"])) for r in a] == [(r["id"], deterministic(r["summary"])) for r in b]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[4, 8], help="group sizes (seeds per group)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--oracle-s", type=float, default=20.0, help="simulated s of the oracle runs")
    ap.add_argument("--tcn-s", type=float, default=40.0, help="simulated s of the TCN runs")
    ap.add_argument("--no-process", action="store_true", help="leave out one process per run")
    ap.add_argument("--json", type=Path, help="also write the rows here")
    args = ap.parse_args()
    modes = [m for m in MODES if not (m == "process" and args.no_process)]
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())} ({os.cpu_count()} CPUs)")
    rows = []
    for label, model, duration in (("oracle", "oracle", args.oracle_s), ("TCN", "builtin", args.tcn_s)):
        for size in args.sizes:
            group = specs(model, duration, size)
            # imports, the model, compiled code, first-call paths: loaded once, as in a long sweep
            run_spec(group[0])
            run_group(group[:1])
            got: dict[str, list[tuple[float, float]]] = {m: [] for m in modes}
            for repeat in range(args.repeats):
                baseline = None
                for mode in modes:
                    if mode == "process" and repeat > 0:
                        continue
                    cpu, wall, records = timed(mode, group)
                    got[mode].append((cpu, wall))
                    if mode == "sequential":
                        baseline = records
                    elif mode == "lockstep" and not same(records, baseline):
                        raise SystemExit(f"{label} x{size}: a lockstep record differs from the run alone")
            seq_cpu = [c for c, _ in got["sequential"]]
            seq_wall = [w for _, w in got["sequential"]]
            for mode in modes:
                cpu = [c for c, _ in got[mode]]
                wall = [w for _, w in got[mode]]
                n = len(cpu)
                rows.append({
                    "case": label, "simulated_s": duration, "runs": size, "mode": mode, "repeats": n,
                    "cpu_s": round(statistics.median(cpu), 3), "wall_s": round(statistics.median(wall), 3),
                    # per repeat against the sequential run of the same repeat, then the median
                    "cpu_vs_sequential": round(statistics.median(c / s for c, s in zip(cpu, seq_cpu[:n])), 3),
                    "wall_vs_sequential": round(statistics.median(w / s for w, s in zip(wall, seq_wall[:n])), 3),
                })
                r = rows[-1]
                print(f"{label:6} {duration:5.0f} s x{size:<2} {mode:10} CPU {r['cpu_s']:7.3f} s "
                      f"({r['cpu_vs_sequential']:.3f}x sequential)  wall {r['wall_s']:7.3f} s "
                      f"({r['wall_vs_sequential']:.3f}x)", flush=True)
    load = os.getloadavg()
    print(f"load average after: {' '.join(f'{x:.2f}' for x in load)}")
    for r in rows:
        if r["mode"] == "lockstep":
            ratio = r["cpu_vs_sequential"]
            verdict = "faster" if ratio < 1 - NOISE else "slower" if ratio > 1 + NOISE else "no faster, no slower"
            print(f"lockstep {r['case']} x{r['runs']}: {verdict} than sequential in CPU time "
                  f"({ratio:.3f}x; equal within {NOISE:.0%}), {r['wall_vs_sequential']:.3f}x in wall time")
    if args.json:
        args.json.write_text(json.dumps({"load_after": load, "rows": rows}, indent=1) + "\n")


if __name__ == "__main__":
    main()
