"""Run-directory columns are declared once (syncsbc.core.columns): what a run writes is what a reader reads."""

from __future__ import annotations

import pytest

import syncsbc
from syncsbc.core import columns as C
from syncsbc.errors import UserError
from syncsbc.learn.dataset import CLASSES
from syncsbc.report.rundir import RunDir


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    scenario = syncsbc.load_scenario(
        "scenarios/examples/esb-oracle-aggregation.yaml", overrides=["duration_s=3", "robots.count=3"]
    )
    return syncsbc.simulate(scenario).write(tmp_path_factory.mktemp("run") / "r")


def _header(path) -> list[str]:
    return path.read_text().splitlines()[0].split(",")


def test_every_written_header_is_the_declared_one(run_dir):
    assert _header(run_dir / "metrics.csv") == list(C.METRICS_COLUMNS)
    assert _header(run_dir / "robots.csv") == list(C.ROBOTS_COLUMNS)
    assert _header(run_dir / "messages.csv") == list(C.MESSAGES_COLUMNS)
    assert _header(run_dir / "beliefs.csv") == C.belief_columns(tuple(CLASSES))


def test_what_a_reader_requires_is_what_a_writer_writes(run_dir):
    assert set(C.METRICS_REQUIRED) <= set(C.METRICS_COLUMNS)
    assert set(C.ROBOTS_REQUIRED) <= set(C.ROBOTS_COLUMNS)
    assert C.MESSAGES_COLUMNS[0] in C.TIME_COLUMNS and set(C.MESSAGES_REQUIRED) <= set(C.MESSAGES_COLUMNS)
    assert set(C.BELIEFS_REQUIRED) <= set(C.belief_columns(("x", "y")))
    run = RunDir(run_dir)
    assert set(C.METRICS_COLUMNS) == set(run.metrics)
    assert run.robots is not None and run.beliefs is not None
    assert set(run.messages) == {"time_s", *C.MESSAGES_COLUMNS[1:]}


def test_a_missing_required_column_is_named(run_dir, tmp_path):
    lines = (run_dir / "robots.csv").read_text().splitlines()
    dropped = C.ROBOTS_REQUIRED[-1]
    keep = [i for i, c in enumerate(lines[0].split(",")) if c != dropped]
    (tmp_path / "summary.json").write_text((run_dir / "summary.json").read_text())
    (tmp_path / "robots.csv").write_text("\n".join(",".join(r.split(",")[i] for i in keep) for r in lines) + "\n")
    with pytest.raises(UserError, match=f"missing column.*{dropped}"):
        RunDir(tmp_path).robots
