"""Rows streamed to the run directory: the same files as a run held in memory, and memory that stays flat.

``syncsbc run --stream`` writes robots.csv, tof.npz, messages.csv and beliefs.csv while the run goes, in
chunks (set small here so that a short run crosses many chunk boundaries); every file of its run
directory, summary.json included, must fingerprint as the in-memory run's (``--no-stream``).
Boundedness is checked on allocations, not time: feeding a stream ten times more rows must not raise its
traced peak, a journal's compacted columns cost a few dozen bytes per message, and a streamed journal
that keeps no chunks and a streamed belief log less.
"""

from __future__ import annotations

import json
import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from syncsbc.cli import app
from syncsbc.net import journal as journal_module
from syncsbc.measure.messages import MessageTally
from syncsbc.net.journal import MessageJournal
from syncsbc.pipeline import beliefs as beliefs_module
from syncsbc.pipeline import stream as stream_module
from syncsbc.pipeline.stream import RunStream, should_stream
from syncsbc.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "fixtures"))
from rundir_identity import fingerprint_file  # noqa: E402

SCENARIO = ROOT / "scenarios" / "examples" / "esb-oracle-aggregation.yaml"
PHYSICS_ONLY = ROOT / "scenarios" / "examples" / "aggregation-a1.yaml"  # protocol.stack: none, no journal
PARTITION = ROOT / "scenarios" / "examples" / "partition.yaml"  # a protocol stack, messages dropped by a partition


def fingerprints(run_dir: Path) -> dict[str, str]:
    return {p.name: fingerprint_file(p) for p in sorted(run_dir.iterdir())}


@pytest.mark.parametrize("scenario, settings", [
    (SCENARIO, ["duration_s=3"]),
    (PHYSICS_ONLY, ["duration_s=3"]),
    (PARTITION, ["classifier.model=oracle"]),  # 120 s: partitions, a crash, a blackout; all robots conclude
], ids=["esb-oracle", "physics-only", "partition-oracle"])
def test_streamed_run_directory_is_the_in_memory_one(scenario, settings, tmp_path, monkeypatch):
    monkeypatch.setattr(stream_module, "CHUNK_ROWS", 40)
    monkeypatch.setattr(stream_module, "CHUNK_READS", 150)
    monkeypatch.setattr(journal_module, "CHUNK_ENTRIES", 7)
    monkeypatch.setattr(beliefs_module, "BLOCK_ROWS", 5)
    runner = CliRunner()
    dirs = {}
    for mode in ("--stream", "--no-stream"):
        out = tmp_path / mode.strip("-")
        sets = [arg for setting in settings for arg in ("--set", setting)]
        res = runner.invoke(app, ["run", str(scenario), *sets, mode, "-q", "-o", str(out)])
        assert res.exit_code == 0, res.output
        dirs[mode] = out
    streamed, held = fingerprints(dirs["--stream"]), fingerprints(dirs["--no-stream"])
    assert sorted(streamed) == sorted(held)  # no spool or other file left behind
    assert streamed == held
    assert len((dirs["--stream"] / "robots.csv").read_text().splitlines()) > 2 * 40
    if scenario is not PHYSICS_ONLY:  # several journal chunks crossed
        assert (dirs["--stream"] / "messages.csv").read_text().count(",send,") > 3 * 7
    if scenario is PARTITION:  # many belief blocks, drops by the partition, a crash in robot_faults
        text = (dirs["--stream"] / "messages.csv").read_text()
        assert text.count(",send,") > 50 * 7 and ",partition," in text
        assert len((dirs["--stream"] / "beliefs.csv").read_text().splitlines()) > 20 * 5
        summary = json.loads((dirs["--stream"] / "summary.json").read_text())
        assert summary["robot_faults"] and summary["sync"]["segments"][0]["concluded"] == 8


def test_streamed_result_writes_elsewhere_and_reads_its_rows_back(tmp_path):
    from syncsbc.pipeline.simulation import simulate

    sc = load_scenario(SCENARIO, overrides=["duration_s=2"])
    result = simulate(sc, out_dir=tmp_path / "a", stream=True)
    assert len(result.robots) == 0 and set(result.streamed) == {"robots.csv", "tof.npz"}
    result.write(tmp_path / "a")
    result.write(tmp_path / "b")
    assert fingerprints(tmp_path / "a") == fingerprints(tmp_path / "b")
    assert len(result.frames.robots) == len((tmp_path / "a" / "robots.csv").read_text().splitlines()) - 1


def test_streaming_is_the_default_only_for_runs_with_large_rows():
    small = load_scenario(SCENARIO, overrides=["duration_s=60"])
    large = load_scenario(ROOT / "scenarios" / "examples" / "robots-1000.yaml", overrides=["duration_s=520"])
    assert not should_stream(small) and should_stream(large)
    assert should_stream(small, True) and not should_stream(large, False)


def feed(stream: RunStream, samples: int, n: int) -> None:
    rng = np.random.default_rng(0)
    for k in range(samples):
        block = np.zeros((n, 9))
        block[:, 0], block[:, 1], block[:, 2:4] = k * 0.1, np.arange(n), rng.uniform(0, 2, (n, 2))
        stream.robots(block)
        robots = np.arange(n)
        stream.tof(robots, np.full(n, k * 0.1), rng.uniform(0, 0.2, n))


def traced_peak(samples: int, out: Path, n: int = 40) -> int:
    stream = RunStream(out, n, tof=True, radius_m=None)
    tracemalloc.start()
    try:
        feed(stream, samples, n)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
        stream.close()


def test_a_stream_holds_no_more_rows_for_a_longer_run(tmp_path, monkeypatch):
    monkeypatch.setattr(stream_module, "CHUNK_ROWS", 400)
    monkeypatch.setattr(stream_module, "CHUNK_READS", 400)
    short, long = traced_peak(300, tmp_path / "short"), traced_peak(3000, tmp_path / "long")
    held = 3000 * 40 * (9 + 3) * 8  # what the longer run's rows and reads take in memory
    assert long - short < held / 50
    with np.load(tmp_path / "long" / "tof.npz") as z:
        assert len(z["time_s_3"]) == 3000 and np.all(np.diff(z["time_s_3"]) > 0)
        assert z["tof_m_39"].dtype == float and len(z.files) == 80
    assert len((tmp_path / "long" / "robots.csv").read_text().splitlines()) == 1 + 3000 * 40


def test_a_compacted_journal_costs_a_few_dozen_bytes_per_message(tmp_path, monkeypatch):
    monkeypatch.setattr(journal_module, "CHUNK_ENTRIES", 1000)

    def held(messages: int) -> int:
        journal = MessageJournal(stream=tmp_path / f"m{messages}.csv")
        tracemalloc.start()
        try:
            for k in range(messages):
                mid = journal.send(k * 0.01, k % 50, "vote", 24)
                journal.record(k * 0.01 + 0.005, 1, mid, (k % 7, k % 11 + 7, k % 13 + 18))
            return tracemalloc.get_traced_memory()[0]
        finally:
            tracemalloc.stop()
            journal.close()

    per_message = (held(20_000) - held(2_000)) / 18_000
    assert per_message < 120  # as (t, code, mid, receivers, dup) tuples it is about 400


def test_a_journal_that_keeps_no_chunks_holds_its_messages_and_latencies_only(tmp_path, monkeypatch):
    """Per message: its columns (32 bytes) and the tally's latency and kind of its 3 delivered copies."""
    monkeypatch.setattr(journal_module, "CHUNK_ENTRIES", 1000)

    def held(messages: int, keep: bool) -> int:
        tally = MessageTally()
        journal = MessageJournal(stream=tmp_path / f"m{messages}{keep}.csv", keep=keep, on_chunk=tally.add)
        tracemalloc.start()
        try:
            for k in range(messages):
                mid = journal.send(k * 0.01, k % 50, "vote", 24)
                journal.record(k * 0.01 + 0.005, 1, mid, (k % 7, k % 11 + 7, k % 13 + 18))
                journal.record(k * 0.01 + 0.006, 3, mid, (k % 5 + 31,))
            return tracemalloc.get_traced_memory()[0]
        finally:
            tracemalloc.stop()
            journal.close()

    kept = (held(20_000, True) - held(2_000, True)) / 18_000
    dropped = (held(20_000, False) - held(2_000, False)) / 18_000
    assert dropped < 32 + 3 * 12 + 16 < kept


_HELD_BY_THE_LOG = """
import gc, sys, tracemalloc
from pathlib import Path
import numpy as np
from syncsbc.pipeline import beliefs
from syncsbc.protocols.base import ProtocolView
beliefs.BLOCK_ROWS = 256
m, out = 3, Path(sys.argv[1])

def held(rows, path):
    log = beliefs.BeliefLog(20, m, stream=path if stream else None, classes=("a", "b", "c"))
    tracemalloc.start()
    try:
        for k in range(rows):  # a belief that changes every 2000 rows: few change points
            one = np.eye(m)[(k // 2000) % m]
            log.record(k * 0.01, k % 20, ProtocolView(P=one, I=one, b=one, s=one, anomaly=0.0))
        gc.collect()  # np.savetxt leaves a class per call for the collector
        return tracemalloc.get_traced_memory()[0]
    finally:
        tracemalloc.stop()
        log.close()

stream = sys.argv[2] == "stream"
print(held(2_000, out / "short.csv"), held(20_000, out / "long.csv"))
"""


@pytest.mark.parametrize("mode", ["stream", "memory"])
def test_a_streamed_belief_log_holds_no_more_rows_for_a_longer_run(tmp_path, mode):
    """Measured in a fresh interpreter: in the suite's workers, state other tests leave behind (threads,
    caches) allocates inside a traced window. A log held in memory is the control: it must fail the bound."""
    import subprocess

    done = subprocess.run([sys.executable, "-c", _HELD_BY_THE_LOG, str(tmp_path), mode], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    short, long = map(int, done.stdout.split())
    bound = 18_000 * (3 + 4 * 3) * 8 / 20  # the rows held would take 20 times more
    if mode == "stream":
        assert long - short < bound
        assert len((tmp_path / "long.csv").read_text().splitlines()) == 1 + 20_000
    else:
        assert long - short > 10 * bound
