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
