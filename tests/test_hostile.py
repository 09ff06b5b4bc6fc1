"""The hostile-input corpus (tests/hostile/cases.py): every case ends with its documented exit code and one
line naming the file and field, no traceback, nothing written outside its place, within 10 s of CPU and
1 GiB of memory.

The cases run through the CLI entry point in two driver processes (one per CI core), each under an
address-space cap (``RLIMIT_AS``, set in the child) and a timeout; each test below checks one case's answer.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "hostile"))

from cases import all_cases  # noqa: E402

CASES = {c.name: c for c in all_cases()}
SHARDS = 2
#: CPU seconds a case may use (the issue's bound; wall time on a loaded machine may be longer).
CPU_S = 10.0
#: Memory a case may add to the process, bytes.
MEMORY_B = 1 << 30


@pytest.fixture(scope="module")
def answers(tmp_path_factory) -> dict[str, dict]:
    out = tmp_path_factory.mktemp("hostile")
    env = {**os.environ, "PYTHONHASHSEED": "0", "COLUMNS": "200"}
    procs = [
        subprocess.Popen([sys.executable, str(HERE / "hostile" / "driver.py"), str(out / f"{k}.json"), str(k), str(SHARDS)],
                         env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        for k in range(SHARDS)
    ]
    results: dict[str, dict] = {}
    for k, proc in enumerate(procs):
        _, err = proc.communicate(timeout=900)
        assert proc.returncode == 0, f"driver {k} failed: {err.decode()[-3000:]}"
        for r in json.loads((out / f"{k}.json").read_text()):
            results[r["name"]] = r
    return results


def test_the_corpus_is_large_and_covers_every_input_kind():
    groups = {c.group for c in CASES.values()}
    assert len(CASES) >= 100
    assert {"scenario", "override", "sweep", "rundir", "checkpoint", "store"} <= groups


@pytest.mark.parametrize("name", sorted(CASES))
def test_hostile_case(name: str, answers: dict[str, dict]) -> None:
    case, got = CASES[name], answers[name]
    err = got["stderr"]
    assert "Traceback" not in err, err
    assert got["code"] == case.code, f"exit {got['code']}, expected {case.code}: {err[:500]}"
    lines = [line for line in err.splitlines() if line.strip()]
    if case.lines >= 0:
        assert len(lines) == case.lines, f"{len(lines)} lines on stderr: {err[:800]}"
    for text in case.says:
        assert text in err, f"{text!r} not in {err!r}"
    assert not got["stray"], f"files written outside the case's outputs: {got['stray'][:5]}"
    assert got["cpu_seconds"] <= CPU_S
    assert got["peak_extra_bytes"] <= MEMORY_B


@pytest.mark.parametrize("command", ["plot", "render", "view"])
def test_default_output_beside_a_read_only_run_is_refused_before_any_work(tmp_path, command):
    """Without --out, plot/render/view write beside the run: a run directory that cannot be written is one
    line naming the file, exit 2, before the run is read."""
    if os.geteuid() == 0:  # root writes through permissions; a read-only bind needs privileges we may lack
        ro = tmp_path / "ro"
        ro.mkdir()
        if subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=1m", "tmpfs", str(ro)], capture_output=True).returncode:
            pytest.skip("cannot make a read-only directory here (root ignores permissions and mount is not allowed)")
        try:
            out = subprocess.run([sys.executable, "-m", "syncsbc", command, str(ro)], capture_output=True, text=True, timeout=60)
        finally:
            subprocess.run(["umount", str(ro)], capture_output=True)
    else:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o555)
        out = subprocess.run([sys.executable, "-m", "syncsbc", command, str(ro)], capture_output=True, text=True, timeout=60)
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert out.returncode == 2 and len(lines) == 1, out.stderr
    assert str(ro) in lines[0] and ("read-only" in lines[0] or "permission" in lines[0]), lines[0]
