"""Run hostile cases through the CLI entry point in this one process, under a memory cap and a timeout.

``python tests/hostile/driver.py OUT.json SHARD COUNT`` runs every COUNT-th case starting at SHARD and
writes one result per case: exit code, stderr and stdout text, CPU and wall seconds, files written outside
the case's outputs, and the process's peak memory so far. The address space is capped (``RLIMIT_AS``) at
what the warmed-up interpreter holds plus :data:`CAP_BYTES`, so a case that blows up memory fails with a
MemoryError instead of taking the machine; a case still going after :data:`TIMEOUT_S` wall seconds is
stopped (``SIGALRM``), one that hangs the interpreter by the parent's subprocess timeout.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import resource
import shutil
import signal
import sys
import tempfile
import time
import traceback
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from cases import QUICK, all_cases  # noqa: E402

#: Memory a case may add to the warmed-up process, bytes.
CAP_BYTES = 1 << 30
#: Wall-clock seconds after which a case counts as hung (the CPU-time bound is checked by the test).
TIMEOUT_S = 60


class CaseTimeout(Exception):
    pass


def _alarm(signum, frame):
    raise CaseTimeout(f"over {TIMEOUT_S} s")


def _vm_bytes(key: str) -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1]) * 1024
    return 0


def _snapshot(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*") if p.is_file()}


def _call(argv: list[str]) -> tuple[int, str, str]:
    from syncsbc.cli import main

    out, err = io.StringIO(), io.StringIO()
    code = 0
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            main(list(argv))
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    return code, out.getvalue(), err.getvalue()


def warm_up(work: Path) -> Path:
    """Import what the cases use, and write the run directory the run-directory cases start from."""
    import matplotlib  # noqa: F401
    import safetensors.torch  # noqa: F401
    import torch  # noqa: F401

    import syncsbc.cli  # noqa: F401
    from syncsbc.report import render  # noqa: F401

    base = work / "shared"
    base.mkdir()
    shutil.copy(Path(__file__).resolve().parents[2] / "scenarios" / "examples" / "aggregation-a1.yaml", base / "base.yaml")
    (base / "sc.yaml").write_text(QUICK)
    cwd = os.getcwd()
    os.chdir(base)
    try:
        code, _, err = _call(["run", "sc.yaml", "-q", "--out", "run"])
    finally:
        os.chdir(cwd)
    if code != 0:
        raise SystemExit(f"could not make the shared run directory: {err}")
    return base / "run"


def main(out_path: str, shard: int, count: int) -> None:
    cases = all_cases()[shard::count]
    work = Path(tempfile.mkdtemp(prefix="syncsbc-hostile-"))
    results = []
    try:
        run_dir = warm_up(work) if any(c.needs_run for c in cases) else None
        _call(["scenario", "validate", str(work / "shared" / "sc.yaml")] if run_dir else ["--help"])
        base_vm = _vm_bytes("VmSize")
        cap = base_vm + CAP_BYTES
        resource.setrlimit(resource.RLIMIT_AS, (cap, resource.getrlimit(resource.RLIMIT_AS)[1]))
        base_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
        signal.signal(signal.SIGALRM, _alarm)
        for case in cases:
            sandbox = work / case.name.replace("/", "_") / "s1" / "s2"
            d = sandbox / "case"
            d.mkdir(parents=True)
            os.chdir(d)
            try:
                if case.needs_run:
                    shutil.copytree(run_dir, d / "run")
                case.setup(d)
                before = _snapshot(sandbox.parents[1])
                started, cpu_started = time.perf_counter(), time.process_time()
                signal.alarm(TIMEOUT_S)
                try:
                    code, stdout, stderr = _call(case.argv)
                except BaseException as exc:  # a timeout or a crash the CLI let through
                    code, stdout, stderr = -1, "", f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}"
                finally:
                    signal.alarm(0)
                seconds, cpu_seconds = time.perf_counter() - started, time.process_time() - cpu_started
                after = _snapshot(sandbox.parents[1])
                allowed = tuple(f"s1/s2/case/{o}" for o in case.outputs)
                stray = sorted(p for p in after - before if not p.startswith(allowed))
            finally:
                os.chdir(work)
            results.append({
                "name": case.name, "code": code, "stderr": stderr, "stdout": stdout[-2000:], "seconds": seconds, "cpu_seconds": cpu_seconds,
                "stray": stray, "peak_extra_bytes": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 - base_rss,
                "cap_bytes": CAP_BYTES,
            })
            shutil.rmtree(sandbox.parents[1], ignore_errors=True)
    finally:
        os.chdir("/")
        shutil.rmtree(work, ignore_errors=True)
    Path(out_path).write_text(json.dumps(results))


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))
