"""Sweeps survive their workers: a SIGKILLed loky worker's calls are retried, a call that always kills its
worker comes back through ``on_lost`` (failures.jsonl for a sweep), and a Dask cluster without workers says so."""

from __future__ import annotations

import logging
import os
import signal

import pytest

from syncsbc.errors import UserError
from syncsbc.experiments.executors import MAX_ATTEMPTS, LokyExecutor, completed


def _job(arg):
    x, marker = arg
    if x == 3:  # always kills its worker
        os.kill(os.getpid(), signal.SIGKILL)
    if x == 5 and not os.path.exists(marker):  # kills its worker once, then succeeds
        open(marker, "w").close()
        os.kill(os.getpid(), signal.SIGKILL)
    return x * x


def test_lost_local_workers_are_retried_and_a_killer_call_is_reported(tmp_path):
    marker = str(tmp_path / "killed-once")
    lost = []
    with LokyExecutor(2) as ex:
        got = dict(completed(ex, _job, [(x, marker) for x in range(8)],
                             on_lost=lambda item, attempts, exc: lost.append((item[0], attempts)) or "lost"))
    assert {x: got[(x, marker)] for x in range(8)} == {0: 0, 1: 1, 2: 4, 3: "lost", 4: 16, 5: 25, 6: 36, 7: 49}
    assert lost == [(3, MAX_ATTEMPTS)]


def test_a_dask_cluster_without_workers_says_so():
    distributed = pytest.importorskip("distributed")
    from syncsbc.experiments.executors import DaskExecutor

    cluster = distributed.LocalCluster(n_workers=0, dashboard_address=None, silence_logs=logging.ERROR)
    try:
        with pytest.raises(UserError, match="has no workers"):
            DaskExecutor(cluster.scheduler_address, no_workers_timeout_s=1)
    finally:
        cluster.close()


SCHEDULER = """
import logging, time, distributed
cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp://",
                                   host="127.0.0.1", dashboard_address=None, silence_logs=logging.CRITICAL)
print(cluster.scheduler_address, flush=True)
time.sleep(300)
"""


def test_a_lost_dask_scheduler_ends_the_sweep_with_one_line_exit_1(tmp_path):
    """The scheduler (and its worker) SIGKILLed mid-sweep: `syncsbc sweep --dask` ends with one line, exit 1."""
    pytest.importorskip("distributed")
    import subprocess
    import sys
    import time
    from pathlib import Path

    example = Path(__file__).resolve().parents[1] / "scenarios" / "examples" / "aggregation-a1.yaml"
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(f"name: lost\nscenario: {example}\nset:\n  duration_s: 600\nseeds: 2\n", encoding="utf-8")
    cluster = subprocess.Popen([sys.executable, "-c", SCHEDULER], stdout=subprocess.PIPE, text=True)
    try:
        address = cluster.stdout.readline().strip()
        assert address.startswith("tcp://127.0.0.1:"), address
        run = subprocess.Popen([sys.executable, "-m", "syncsbc", "sweep", str(sweep), "--dask", address,
                                "--out", str(tmp_path / "store")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 60  # the sweep has connected when its store exists
        while not (tmp_path / "store" / "sweep.json").exists() and run.poll() is None and time.monotonic() < deadline:
            time.sleep(0.2)
        time.sleep(1.0)
        os.kill(cluster.pid, signal.SIGKILL)
        _, err = run.communicate(timeout=90)
    finally:
        if cluster.poll() is None:
            cluster.kill()
        cluster.wait()
    assert run.returncode == 1, err
    assert "Traceback" not in err and "ERROR" not in err, err
    failures = [line for line in err.splitlines() if line.startswith("failed:")]
    assert len(failures) == 1 and "lost the Dask scheduler" in failures[0], err
    assert err.rstrip().splitlines()[-1] == failures[0], err  # nothing after the one line
