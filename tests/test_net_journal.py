"""Journal files and determinism: same scenario and seed, byte-identical messages.csv."""

from __future__ import annotations

import numpy as np
import pytest

from syncsbc.measure.messages import delivery_latencies, rate_series, summarize
from syncsbc.net.journal import COLUMNS, MessageJournal
from syncsbc.net.scripted import run_scripted
from syncsbc.scenario.faults import FaultsConfig
from syncsbc.scenario.network import NetworkConfig

BUSY = NetworkConfig.model_validate({
    "radius_m": 0.7,
    "latency": {"model": "lognormal", "mean_s": 0.05, "per": "copy"},
    "loss": {"model": "gilbert_elliott"},
    "duplicate_p": 0.05,
    "range_check": "both",
    "capacity": {"bitrate_bps": 20000, "queue_limit": 2, "collisions": True},
})
FAULTS = FaultsConfig.model_validate({
    "partitions": [{"groups": [[0, 1, 2]], "start_s": 2.0, "duration_s": 2.0}],
    "crashes": [{"robot": "random", "at_s": 1.0, "restart_after_s": 1.0}],
    "isolate": [{"start_s": 5.0, "duration_s": 1.0}],
})


def moving(t):
    rng = np.random.default_rng(0)
    p0, v = rng.uniform(0, 1.5, (10, 2)), rng.uniform(-0.1, 0.1, (10, 2))
    return p0 + v * t


def busy_run(seed):
    return run_scripted(BUSY, moving, duration_s=8.0, faults=FAULTS, seed=seed, periodic_hz=5.0)


def test_same_seed_byte_identical_csv_other_seed_differs(tmp_path):
    a = busy_run(11).journal.write_csv(tmp_path / "a.csv").read_bytes()
    b = busy_run(11).journal.write_csv(tmp_path / "b.csv").read_bytes()
    c = busy_run(12).journal.write_csv(tmp_path / "c.csv").read_bytes()
    assert a == b
    assert a != c
    assert all(isinstance(e[3], tuple) for e in busy_run(11).journal.entries)
    assert a.splitlines()[0].decode() == ",".join(COLUMNS)


def test_csv_round_trip_keeps_bytes_and_summary(tmp_path):
    run = busy_run(3)
    path = run.journal.write_csv(tmp_path / "messages.csv")
    back = MessageJournal.read_csv(path)
    assert back.write_csv(tmp_path / "again.csv").read_bytes() == path.read_bytes()
    assert summarize(back.columns(), 8.0, 10) == summarize(run.journal.columns(), 8.0, 10)
    assert len(back) == len(run.journal) == len(path.read_text().splitlines()) - 1


def test_read_csv_refuses_other_files(tmp_path):
    bad = tmp_path / "x.csv"
    bad.write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="not a messages.csv"):
        MessageJournal.read_csv(bad)


def test_summary_is_json_ready_and_split_by_kind():
    import json

    run = busy_run(5)
    s = summarize(run.journal.columns(), 8.0, 10)
    json.dumps(s)
    assert set(s["by_kind"]) == {"beacon"}
    assert s["by_kind"]["beacon"]["delivered"] == s["delivered"]
    assert s["per_robot_per_s"]["sent"] == pytest.approx(s["sent"] / 80.0)
    assert s["bytes"]["delivered"] == 16 * s["delivered"]
    assert sum(s["dropped"].values()) == s["dropped_total"] > 0
    assert s["latency_s"]["p50"] <= s["latency_s"]["p95"] <= s["latency_s"]["p99"] <= s["latency_s"]["max"]


def test_empty_journal_summary():
    s = summarize(MessageJournal().columns(), 10.0, 8)
    assert s["sent"] == s["copies"] == 0 and s["latency_s"] is None and s["delivery_ratio"] is None


def test_rate_series_and_latencies_agree_with_the_summary():
    run = busy_run(6)
    s = summarize(run.journal.columns(), 8.0, 10)
    series = rate_series(run.journal.columns(), 8.0, bin_s=0.5)
    assert series["sent"].sum() * 0.5 == s["sent"]
    assert series["delivered"].sum() * 0.5 == s["delivered"]
    lat = delivery_latencies(run.journal.columns())
    assert len(lat) == s["delivered"] and np.median(lat) == pytest.approx(s["latency_s"]["p50"])


def test_kinds_that_need_quoting_round_trip(tmp_path):
    import csv

    journal = MessageJournal()
    mid = journal.send(0.5, 3, 'odd, "quoted" kind', 20)
    journal.record(0.75, 1, mid, (1, 2))
    path = journal.write_csv(tmp_path / "m.csv")
    rows = list(csv.reader(path.open()))
    assert rows[1][3] == rows[2][3] == 'odd, "quoted" kind' and len(rows) == 4
    assert MessageJournal.read_csv(path).write_csv(tmp_path / "n.csv").read_bytes() == path.read_bytes()
    assert [r[7] for r in rows[2:]] == ["0.25", "0.25"]


def test_statistics_per_message_kind():
    journal = MessageJournal()
    a = journal.send(0.0, 0, "gossip", 10)
    b = journal.send(0.1, 1, "ibs", 30)
    c = journal.send(0.2, 0, "gossip", 10)
    journal.record(0.05, 1, a, (1, 2))
    journal.record(0.1, 2 + 1, b, (0,))  # dropped: loss
    journal.record(0.4, 1, c, (2,))
    s = summarize(journal.columns(), 1.0, 3)
    assert list(s["by_kind"]) == ["gossip", "ibs"]
    g, i = s["by_kind"]["gossip"], s["by_kind"]["ibs"]
    assert (g["sent"], g["delivered"], g["bytes"]["sent"], g["dropped_total"]) == (2, 3, 20, 0)
    assert (i["sent"], i["delivered"], i["dropped"]["loss"]) == (1, 0, 1)
    assert i["latency_s"] is None and g["latency_s"]["max"] == pytest.approx(0.2)
    assert delivery_latencies(journal.columns(), "gossip").tolist() == pytest.approx([0.05, 0.05, 0.2])
    assert delivery_latencies(journal.columns(), "nothing").size == 0
