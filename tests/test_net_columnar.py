"""The medium's lean paths and the columnar journal decide and record exactly what the general paths do.

The lean paths (a broadcast that only loss can stop, one arrival per transmission or a bare event per
copy, journal entries appended in one call) are switched off on a twin medium, which then takes every
general check; both twins see the same seeded random broadcasts and must journal the same bytes and
deliver the same messages at the same times. The journal's compaction into column chunks (and its
streaming) must not change what it reads back.
"""

from __future__ import annotations

import numpy as np
import pytest
import simpy
from hypothesis import given, settings
from hypothesis import strategies as st

from syncsbc.core.rng import RandomStreams
from syncsbc.net import journal as journal_module
from syncsbc.net.journal import MessageJournal
from syncsbc.net.medium import Medium
from syncsbc.net.scripted import Beacon
from syncsbc.scenario.faults import FaultsConfig
from syncsbc.scenario.network import NetworkConfig

LATENCIES = {
    "exp-tx": {"model": "exponential", "min_s": 0.002, "mean_s": 0.05, "per": "transmission"},
    "exp-copy": {"model": "exponential", "min_s": 0.002, "mean_s": 0.05, "per": "copy"},
    "const-copy": {"model": "constant", "delay_s": 0.01, "per": "copy"},
    "uniform-tx": {"model": "uniform", "low_s": 0.0, "high_s": 0.03, "per": "transmission"},
}
#: Channel capacities: slow radios (beacons on air for about 1 to 100 ms) make queues fill and copies collide.
CAPACITIES = {
    "none": {},
    "queue": {"bitrate_bps": 2_000, "queue_limit": 1},
    "collisions": {"bitrate_bps": 250_000, "collisions": True},
    "both": {"bitrate_bps": 2_000, "queue_limit": 1, "collisions": True},
}


def drive(network: dict, seed: int, n: int, lean: bool, moving: bool, sends: int = 60):
    """Seeded random broadcasts over ``n`` robots (moving or not); (journal csv lines, deliveries)."""
    env = simpy.Environment()
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0.0, 2.0, (n, 2))
    base, vel = pos.copy(), rng.uniform(-0.2, 0.2, (n, 2))
    got: list[tuple[float, int, int]] = []
    journal = MessageJournal()
    cfg = NetworkConfig.model_validate({"radius_m": 0.8, **network})
    medium = Medium(env, cfg, FaultsConfig(), RandomStreams(seed), n, lambda: pos,
                    lambda j, m: got.append((env.now, j, m.seq)), journal)
    if not lean:
        medium._lean = medium._lean_tx = medium._simple_arrival = False
        medium._lean_capacity = medium._collision_arrival = False
    times = np.sort(rng.uniform(0.0, 3.0, sends))
    senders = rng.integers(0, n, sends)

    def script():
        for k, (t, i) in enumerate(zip(times.tolist(), senders.tolist())):
            yield env.timeout(t - env.now)
            medium.broadcast(i, Beacon(sender=i, seq=k))

    def physics():
        while True:
            yield env.timeout(0.02)
            pos[:] = base + vel * env.now

    env.process(script())
    if moving:
        env.process(physics())
    env.run(4.0)
    return list(journal.rows()), got


@settings(max_examples=24, deadline=None)
@given(
    latency=st.sampled_from(sorted(LATENCIES)),
    loss_p=st.sampled_from([0.0, 0.1, 0.5]),
    seed=st.integers(0, 2**16),
    n=st.integers(2, 30),
    moving=st.booleans(),
    capacity=st.sampled_from(sorted(CAPACITIES)),
)
def test_lean_paths_give_the_general_paths_verdicts_draws_and_times(latency, loss_p, seed, n, moving, capacity):
    network = {"latency": LATENCIES[latency], "loss": {"model": "bernoulli", "p": loss_p}}
    if CAPACITIES[capacity]:
        network["capacity"] = CAPACITIES[capacity]
    lean = drive(network, seed, n, lean=True, moving=moving)
    general = drive(network, seed, n, lean=False, moving=moving)
    assert lean == general
    assert any(row[1] == "deliver" for row in lean[0]) or not lean[1]


def test_lean_paths_deliver_in_fifo_order_like_the_general_ones():
    network = {"latency": LATENCIES["exp-copy"], "ordering": "fifo", "loss": {"model": "bernoulli", "p": 0.2}}
    assert drive(network, 7, 12, lean=True, moving=True) == drive(network, 7, 12, lean=False, moving=True)


@pytest.mark.parametrize("chunk", [1, 3, 50])
def test_compacted_and_streamed_journal_reads_back_what_was_recorded(chunk, monkeypatch, tmp_path):
    network = {"latency": LATENCIES["exp-copy"], "loss": {"model": "bernoulli", "p": 0.3}, "duplicate_p": 0.1}
    whole = drive(network, 3, 15, lean=True, moving=True)
    monkeypatch.setattr(journal_module, "CHUNK_ENTRIES", chunk)
    assert drive(network, 3, 15, lean=True, moving=True) == whole

    plain, streamed = MessageJournal(), MessageJournal(stream=tmp_path / "messages.csv")
    rng = np.random.default_rng(chunk)
    for k in range(200):
        receivers = tuple(rng.permutation(9)[: k % 4].tolist())
        for j in (plain, streamed):
            mid = j.send(k * 0.1, k % 7, "beacon" if k % 3 else "vote,x", 20 + k % 5)
            j.record(k * 0.1 + 0.01, 1, mid, receivers)
            j.record(k * 0.1 + 0.02, 2, mid, (k % 9,), dup=bool(k % 2))
    assert streamed.entries == plain.entries and streamed.messages == plain.messages
    assert len(streamed) == len(plain)
    a, b = plain.columns(), streamed.columns()
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
    assert a["t_s"].dtype == float and a["code"].dtype == np.int8 and a["receiver"].dtype == np.int64
    plain.write_csv(tmp_path / "plain.csv")
    streamed.write_csv(tmp_path / "messages.csv")  # closes the stream: the file is already in place
    streamed.write_csv(tmp_path / "copy.csv")
    want = (tmp_path / "plain.csv").read_bytes()
    assert (tmp_path / "messages.csv").read_bytes() == want == (tmp_path / "copy.csv").read_bytes()
    assert MessageJournal.read_csv(tmp_path / "messages.csv").write_csv(tmp_path / "again.csv").read_bytes() == want


@pytest.mark.parametrize("chunk", [1, 3, 50])
def test_a_journal_that_keeps_no_chunks_tallies_and_reads_back_what_was_recorded(chunk, monkeypatch, tmp_path):
    """Dropped once written, its rows come back from its file; the tally fed chunk by chunk gives the
    summary of all the rows at once, key for key and float for float."""
    from syncsbc.measure.messages import MessageTally, summarize

    monkeypatch.setattr(journal_module, "CHUNK_ENTRIES", chunk)
    tally = MessageTally()
    plain = MessageJournal()
    dropped = MessageJournal(stream=tmp_path / "messages.csv", keep=False, on_chunk=tally.add)
    rng = np.random.default_rng(chunk)
    for k in range(300):
        receivers = tuple(rng.permutation(9)[: k % 4].tolist())
        for j in (plain, dropped):
            mid = j.send(k * 0.1, k % 7, ("beacon", "vote,x", "state")[k % 3], 20 + k % 5)
            j.record(k * 0.1 + 0.01 * (1 + k % 5), 1, mid, receivers)
            j.record(k * 0.1 + 0.02, 2 + k % 4, mid, (k % 9,), dup=bool(k % 2))
            if k % 5 == 0:
                j.record(k * 0.1 + 0.03, 1, mid, (k % 8,), dup=True)
    assert not dropped._chunks  # nothing compacted is held
    assert list(dropped.rows()) == list(plain.rows()) and len(dropped) == len(plain)
    assert dropped.messages == plain.messages and dropped.kind_names == plain.kind_names
    a, b = plain.columns(), dropped.columns()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
    dropped.compact()
    assert tally.summary(30.0, 9) == summarize(a, 30.0, 9)
    assert tally.summary(30.0, 9)["latency_s"]["p95"] > 0 and len(tally.summary(30.0, 9)["by_kind"]) == 3
    want_sends = (a["t_s"][a["code"] == 0], a["bytes"][a["code"] == 0], a["sender"][a["code"] == 0])
    t, kinds, nbytes, senders = dropped.send_table()
    for got, want in zip((t, nbytes, senders), want_sends):
        np.testing.assert_array_equal(got, want)
    assert kinds == [a["kind_names"][k] for k in a["kind_code"][a["code"] == 0]]
    plain.write_csv(tmp_path / "plain.csv")
    dropped.write_csv(tmp_path / "copy.csv")
    assert (tmp_path / "messages.csv").read_bytes() == (tmp_path / "plain.csv").read_bytes()
    assert (tmp_path / "copy.csv").read_bytes() == (tmp_path / "plain.csv").read_bytes()
    with pytest.raises(ValueError, match="needs a stream"):
        MessageJournal(keep=False)


def test_recording_through_the_appenders_leaves_no_object_for_the_garbage_collector():
    """Pending entries are array columns plus references to existing receiver tuples: recording a
    send and its delivery allocates nothing the collector tracks (one tuple per entry did, and its
    survivors cost a full collection per few thousand messages)."""
    import gc

    journal = MessageJournal()
    hot = journal.appenders()
    recv = (1, 2, 3)
    gc.collect()
    gc.disable()
    try:
        before = len(gc.get_objects())
        for k in range(journal_module.CHUNK_ENTRIES - 1):
            mid = len(hot.senders)
            hot.t(k * 0.01), hot.key(mid << journal_module.KEY_SHIFT), hot.sender(k % 7), hot.nbytes(16)
            hot.kind("beacon")
            hot.t(k * 0.01 + 0.005), hot.key(journal_module.key(mid, 1)), hot.receivers(recv)
        grown = len(gc.get_objects()) - before
    finally:
        gc.enable()
    assert grown <= 2  # list growth aside: no object per entry
    columns = journal.columns()
    assert len(columns["t_s"]) == 4 * (journal_module.CHUNK_ENTRIES - 1)
    assert columns["receiver"][1:4].tolist() == [1, 2, 3] and columns["msg_id"][-1] == journal_module.CHUNK_ENTRIES - 2


def test_lean_per_copy_fifo_forgets_link_times_only_once_they_have_passed():
    """Latency per copy with FIFO: a sender's per-link times are dropped when all its copies have arrived;
    a copy sent while an earlier one is in flight is still held behind it on the same link."""
    network = {"latency": {"model": "uniform", "low_s": 0.0, "high_s": 0.5, "per": "copy"}, "ordering": "fifo"}
    lean = drive(network, 11, 6, lean=True, moving=False, sends=400)
    assert lean == drive(network, 11, 6, lean=False, moving=False, sends=400)
    rows = [r for r in lean[0] if r[1] == "deliver"]
    sent = {r[2]: r[0] for r in lean[0] if r[1] == "send"}
    last: dict[tuple[int, int], tuple[int, float]] = {}
    held = 0
    for t, _, mid, _, sender, receiver, *_ in rows:
        prev = last.get((sender, receiver))
        assert prev is None or prev[0] < mid  # never overtaken on a link
        held += prev is not None and t == prev[1]
        last[sender, receiver] = (mid, t)
    assert held > 0  # some copies really were held (the uniform spread exceeds the send spacing)


@pytest.mark.parametrize("capacity", ["queue", "collisions", "both"])
@pytest.mark.parametrize("latency", ["exp-tx", "uniform-tx"])
def test_lean_capacity_path_queues_and_collides_as_the_general_one(capacity, latency):
    """A busy channel (30 robots, 400 sends in 3 s over slow radios) fills queues and collides copies, and
    the lean path journals exactly what the general one does."""
    network = {"latency": LATENCIES[latency], "loss": {"model": "bernoulli", "p": 0.1},
               "capacity": CAPACITIES[capacity]}
    lean = drive(network, 11, 30, lean=True, moving=True, sends=400)
    assert lean == drive(network, 11, 30, lean=False, moving=True, sends=400)
    reasons = {row[8] for row in lean[0]}
    assert ("queue_full" in reasons) == (capacity != "collisions")
    assert ("collision" in reasons) == (capacity != "queue")
