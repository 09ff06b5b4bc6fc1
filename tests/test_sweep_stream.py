"""Sweep runs with large rows stream them (syncsbc.experiments.scratch): the same records and kept run
directories as runs held in memory, scratch directories that are gone afterwards, raised or not, and the
same decision as ``syncsbc run``'s.

Streaming is forced with a threshold of 0 bytes and chunks set small, so that a run of a few simulated
seconds crosses many chunk boundaries of robots.csv, the ToF spool and the message journal.
"""

from __future__ import annotations

import math
import sys
import tempfile
from pathlib import Path

import pytest

from syncsbc.experiments.executors import make_executor
from syncsbc.experiments.lockstep import run_group
from syncsbc.experiments.store import read_records
from syncsbc.experiments.sweep import Sweep, SweepFile, deterministic, expand, run_spec, run_sweep
from syncsbc.net import journal as journal_module
from syncsbc.pipeline import simulation as simulation_module
from syncsbc.pipeline import stream as stream_module
from syncsbc.pipeline.stream import held_bytes
from syncsbc.scenario import Scenario
from syncsbc.sim.kernel import Kernel

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "fixtures"))
from rundir_identity import fingerprint_file  # noqa: E402

EXAMPLES = ROOT / "scenarios" / "examples"
CHUNK_ROWS = 40

# A partition, a crash and its restart within 4 s: faults, the journal and beliefs all have rows; the
# physics-only grid point streams robots.csv and tof.npz without a journal.
PARTITION = {"duration_s": 4, "classifier.model": "oracle", "faults.crashes.0.at_s": 1,
             "faults.crashes.0.restart_after_s": 1.5, "faults.partitions.0.start_s": 0.5}


def sweep_of(scenario: str, settings: dict, grid: dict | None = None, seeds=2) -> Sweep:
    run_set = SweepFile.model_validate({"scenario": scenario, "set": settings, "grid": grid, "seeds": seeds})
    specs = expand(run_set, EXAMPLES)
    return Sweep("s", "<test>", str(EXAMPLES / scenario), specs, list(run_set.metrics), run_set.varied_keys())


SWEEPS = {
    "partition": lambda: sweep_of("partition.yaml", PARTITION, {"protocol.stack": ["esi", "none"]}),
    "esb-oracle": lambda: sweep_of("esb-oracle-aggregation.yaml", {"duration_s": 3}),
}


def comparable(record: dict) -> dict:
    out = {k: v for k, v in record.items() if k != "wall_time_s"}
    out["summary"] = deterministic(record["summary"])
    return out


def fingerprints(directory: Path) -> dict[str, str]:
    return {p.name: fingerprint_file(p) for p in sorted(directory.iterdir())}


@pytest.fixture
def streams(tmp_path, monkeypatch):
    """Small chunks, scratch directories under tmp_path/scratch, and the list of (directory, robots.csv
    lines, files) of every stream closed."""
    monkeypatch.setattr(stream_module, "CHUNK_ROWS", CHUNK_ROWS)
    monkeypatch.setattr(stream_module, "CHUNK_READS", 150)
    monkeypatch.setattr(journal_module, "CHUNK_ENTRIES", 7)
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    closed: list[tuple[Path, int, set[str]]] = []
    close = stream_module.RunStream.close

    def spy(self):
        files = close(self)
        lines = len((self.out / "robots.csv").read_text().splitlines())
        closed.append((self.out, lines, {p.name for p in self.out.iterdir()}))
        return files

    monkeypatch.setattr(stream_module.RunStream, "close", spy)
    return scratch, closed


def run_store(sweep: Sweep, out: Path, keep_runs: bool, lockstep: int = 0) -> dict[str, dict]:
    with make_executor(1) as ex:
        outcome = run_sweep(sweep, out, ex, keep_runs=keep_runs, lockstep=lockstep)
    assert not outcome.failures
    return {r["id"]: comparable(r) for r in read_records(out / "results.jsonl")}


@pytest.mark.parametrize("keep_runs", [False, True], ids=["scratch", "keep-runs"])
@pytest.mark.parametrize("lockstep", [0, 2], ids=["alone", "lockstep"])
@pytest.mark.parametrize("name", sorted(SWEEPS))
def test_streamed_sweep_runs_give_the_records_of_runs_held_in_memory(name, lockstep, keep_runs, tmp_path, streams,
                                                                     monkeypatch):
    scratch, closed = streams
    sweep = SWEEPS[name]()
    monkeypatch.setattr(stream_module, "AUTO_STREAM_BYTES", math.inf)
    held = run_store(sweep, tmp_path / "held", keep_runs)
    assert closed == []  # nothing streamed
    monkeypatch.setattr(stream_module, "AUTO_STREAM_BYTES", 0)
    streamed = run_store(sweep, tmp_path / "streamed", keep_runs, lockstep)
    assert streamed == held and len(held) == len(sweep.specs)

    assert len(closed) == len(sweep.specs)
    with_protocol = sum(s.scenario["protocol"]["stack"] != "none" for s in sweep.specs)
    assert sum("messages.csv" in files for _, _, files in closed) == with_protocol > 0
    assert all(lines > 2 * CHUNK_ROWS and "tof.npz" in files for _, lines, files in closed)
    assert list(scratch.iterdir()) == []  # every scratch directory removed
    if keep_runs:  # streamed into the kept run directories themselves, which equal the in-memory ones
        assert sorted(d for d, _, _ in closed) == sorted((tmp_path / "streamed" / "runs" / s.id).resolve()
                                                         for s in sweep.specs)
        for spec in sweep.specs:
            a, b = (tmp_path / mode / "runs" / spec.id for mode in ("held", "streamed"))
            assert fingerprints(a) == fingerprints(b)
    else:
        assert all(d.parent == scratch and d.name.startswith("syncsbc-") for d, _, _ in closed)
        assert not (tmp_path / "streamed" / "runs").exists()


def test_sweep_runs_stream_exactly_when_syncsbc_run_would(streams, monkeypatch):
    scratch, closed = streams
    spec = SWEEPS["esb-oracle"]().specs[0]
    rows = held_bytes(Scenario.model_validate(spec.scenario))
    monkeypatch.setattr(stream_module, "AUTO_STREAM_BYTES", rows)  # not more than the threshold: in memory
    assert "summary" in run_spec(spec) and closed == []
    monkeypatch.setattr(stream_module, "AUTO_STREAM_BYTES", rows - 1)
    assert "summary" in run_spec(spec) and len(closed) == 1
    assert list(scratch.iterdir()) == []


def test_a_streamed_run_that_raises_leaves_no_scratch_directory(streams, monkeypatch):
    scratch, closed = streams
    specs = SWEEPS["partition"]().specs[:2]  # seeds 0 and 1 of the ESI point: one lockstep group
    monkeypatch.setattr(stream_module, "AUTO_STREAM_BYTES", 0)

    def fail(*args, **kwargs):
        raise RuntimeError("results failed")

    with monkeypatch.context() as m:  # raises after the stream closed, while the results are put together
        m.setattr(simulation_module, "add_onboard_results", fail)
        assert "results failed" in run_spec(specs[0])["error"]
        assert all("results failed" in r["error"] for r in run_group(specs))
    assert len(closed) == 3 and list(scratch.iterdir()) == []

    advance = Kernel.advance

    def fail_seed_1(self, until_s):  # raises mid-run, with the stream open
        if self.scenario.seed == 1 and until_s > 2:
            raise RuntimeError("advance failed")
        advance(self, until_s)

    monkeypatch.setattr(Kernel, "advance", fail_seed_1)
    records = run_group(specs)
    assert "summary" in records[0] and "advance failed" in records[1]["error"]
    assert "advance failed" in run_spec(specs[1])["error"]
    assert list(scratch.iterdir()) == []
