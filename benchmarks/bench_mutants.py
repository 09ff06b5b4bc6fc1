"""Kill ratio of the conformance kit on the mutant corpus (tests/mutants), and which checks kill.

Each mutant is checked as ``syncsbc check MODULE:CLASS --examples N --seed S --fail-fast --no-shrink``
would (``check_protocol`` in process). Printed: one row per mutant (the checks that caught it, CPU
seconds), the kill ratio of the whole kit, and the kill ratio of the checks that know nothing of the
built-in stacks (deterministic, isolated, well formed, sizes, agreement, liveness: no INVARIANTS, no
component specifications), measured the same way in the same run.

    python benchmarks/bench_mutants.py [--examples N] [--seed S] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from syncsbc.testing.checks import check_protocol

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from mutants import CORPUS  # noqa: E402

GENERIC = ("deterministic", "isolated", "well-formed", "sizes", "agreement", "liveness")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--examples", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    rows = []
    for cls in CORPUS:
        t0 = time.process_time()
        full = check_protocol(cls, examples=args.examples, seed=args.seed, fail_fast=True, shrink=False)
        t1 = time.process_time()
        generic = check_protocol(cls, examples=args.examples, seed=args.seed, fail_fast=True, shrink=False, only=GENERIC)
        rows.append({"mutant": cls.__name__, "caught_by": full.failed, "generic_caught_by": generic.failed,
                     "cpu_s": round(t1 - t0, 2)})
        print(f"{cls.__name__:28s} {','.join(full.failed) or 'SURVIVED':32s} generic: "
              f"{','.join(generic.failed) or 'survived':28s} {t1 - t0:6.1f} s", flush=True)
    n = len(rows)
    kit = sum(1 for r in rows if r["caught_by"])
    gen = sum(1 for r in rows if r["generic_caught_by"])
    print(f"kill ratio: {kit}/{n} = {kit / n:.0%} (whole kit); generic checks alone: {gen}/{n} = {gen / n:.0%}; "
          f"{args.examples} examples, seed {args.seed}")
    if args.json:
        args.json.write_text(json.dumps({"examples": args.examples, "seed": args.seed, "rows": rows,
                                         "kill_ratio": kit / n, "generic_kill_ratio": gen / n}, indent=1) + "\n")


if __name__ == "__main__":
    main()
