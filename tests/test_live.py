"""Live mode's parts without a live run: the datagram codec, loopback only, refused scenarios, compare."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from syncsbc.cli import main
from syncsbc.errors import UserError
from syncsbc.live.codec import DecodeError, Envelope, decode, encode
from syncsbc.live.compare import compare_runs, row_map
from syncsbc.live.merge import merge
from syncsbc.live.ports import bind_all, loopback
from syncsbc.live.trace import PositionTrace
from syncsbc.protocols.base import Message
from syncsbc.protocols.belief.averaging import AverageMessage
from syncsbc.protocols.belief.entropy import EntropyMessage
from syncsbc.protocols.belief.variance import PredictionMessage
from syncsbc.protocols.examples.majority import VoteMessage
from syncsbc.protocols.sync.gossip import GossipMessage
from syncsbc.protocols.sync.ibs import IbsMessage
from syncsbc.protocols.trigger import StateMessage
from syncsbc.protocols.wire import f32

MESSAGES = [
    GossipMessage(3, epoch=7, bits=(True, False, True)),
    IbsMessage(1, seq=2**24 + 5, state=f32([0.1, 0.2, 0.7]), lanes=((4, 2, (0, 1, 5)), (0, -1, ()))),
    StateMessage(0, seq=9, state=f32([1 / 3, 1 / 3, 1 / 3])),
    AverageMessage(6, seq=1, x=f32([0.25, 0.5, 0.25])),
    EntropyMessage(2, seq=4, choice=1, certainty=f32([0.8])[0]),
    PredictionMessage(5, seq=3, P=f32([0.9, 0.05, 0.05])),
    VoteMessage(7, seq=11, vote=2),
]


def cli(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main(args)
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


@pytest.mark.parametrize("message", MESSAGES, ids=lambda m: m.kind)
def test_every_builtin_message_survives_the_wire_exactly(message):
    env = Envelope(message.sender, 2, 41, 12.5, duplicate=True)
    got_env, got = decode(encode(env, message))
    assert got == message and type(got) is type(message)
    assert got_env == env


def test_a_foreign_or_damaged_datagram_is_refused():
    data = encode(Envelope(0, 0, 0, 0.0), MESSAGES[0])
    for bad in (b"hello", data[:-3], data + b"x", b"SB" + data[2:].replace(b"gossip", b"gossiq")):
        with pytest.raises(DecodeError):
            decode(bad)


def test_a_message_class_is_found_only_among_loaded_ones():
    class Local(Message):
        kind = "local"

    data = encode(Envelope(0, 0, 0, 0.0), Local(0))
    assert decode(data)[1] == Local(0)
    with pytest.raises(DecodeError, match="unknown message class"):
        decode(data.replace(b"Local", b"Lokal"))


@pytest.mark.parametrize("address", ["10.0.0.1", "0.0.0.0", "::1", "192.168.1.2", "localhost"])
def test_only_loopback_v4_addresses_are_accepted(address):
    with pytest.raises(UserError, match="127.0.0.0/8"):
        loopback(address)
    assert loopback("127.0.0.1") == "127.0.0.1" and loopback("127.3.2.1") == "127.3.2.1"


def test_sockets_bind_on_loopback_ports_the_system_picks():
    socks = bind_all("127.0.0.1", 3, 0)
    try:
        ports = {s.getsockname() for s in socks}
        assert len(ports) == 3 and all(h == "127.0.0.1" for h, _ in ports)
    finally:
        for s in socks:
            s.close()


def test_live_refuses_a_non_loopback_address_in_one_line(capsys, tmp_path):
    code, _, err = cli(["live", "scenarios/examples/esb-oracle-aggregation.yaml", "--address", "10.1.2.3",
                        "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and "127.0.0.0/8" in err and "Traceback" not in err
    assert not (tmp_path / "o" / "recorded").exists()  # refused before anything was simulated


@pytest.mark.parametrize("args, fragment", [
    (["--set", "network.capacity.bitrate_bps=250000"], "network.capacity.bitrate_bps"),
    (["--set", "network.occlusion.robots=true"], "network.occlusion"),
    (["--mode", "threads"], "--mode"),
    (["--time-scale", "0"], "--time-scale"),
    (["--port-base", "80"], None),
])
def test_live_refuses_what_it_cannot_run(args, fragment, capsys, tmp_path):
    out = tmp_path / "o"
    code, _, err = cli(["live", "scenarios/examples/esb-oracle-aggregation.yaml", "--duration", "1",
                        "--out", str(out), *args], capsys)
    assert code == 2 and "Traceback" not in err
    if fragment:
        assert fragment in err
        assert not (out / "recorded").exists()


def test_position_trace_holds_the_last_sample():
    rows = np.array([[0.0, 1, 1.0, 1.0], [0.0, 0, 0.0, 0.0], [0.5, 0, 0.2, 0.0], [0.5, 1, 1.2, 1.0]])
    trace = PositionTrace(rows, 2)
    assert trace.at(-1.0).tolist() == [[0.0, 0.0], [1.0, 1.0]]
    assert trace.at(0.49).tolist() == [[0.0, 0.0], [1.0, 1.0]]
    assert trace.at(7.0).tolist() == [[0.2, 0.0], [1.2, 1.0]]
    assert PositionTrace(rows, 2, fixed=True).at(7.0).tolist() == [[0.0, 0.0], [1.0, 1.0]]


def _log(path, *records):
    path.write_text("".join(json.dumps(r) + "\n" for r in records))


def test_merge_accounts_for_every_copy_once(tmp_path):
    # robot 0 sends twice: message A reaches 1, is lost on the wire to 2 (2 up), stopped by loss to 3;
    # message B is handed over to 2 while 2 is down (crashed); robot 1 sends C just before the end (in flight)
    _log(tmp_path / "robot-0.jsonl",
         ["boot", 0.0, 0, True, None],
         ["send", 1.0, 0, 0, "gossip", 9, [1, 2, 3]], ["drop", 1.0, 0, 0, "loss", [3]],
         ["tx", 1.01, 0, 0, [1, 2], 0],
         ["send", 5.0, 0, 1, "gossip", 9, [2]], ["tx", 5.01, 0, 1, [2], 0], ["end", 10.0])
    _log(tmp_path / "robot-1.jsonl", ["boot", 0.0, 0, True, None], ["recv", 1.02, 0, 0, 0, 0],
         ["send", 9.99, 0, 0, "state", 20, [0]], ["end", 10.0])
    _log(tmp_path / "robot-2.jsonl", ["boot", 0.0, 0, True, None], ["end", 10.0])
    _log(tmp_path / "robot-3.jsonl", ["boot", 0.0, 0, True, None], ["end", 10.0])
    merged = merge(tmp_path, 4, 3, duration_s=10.0, scale=1.0, faults=[(4.0, 2, "crash"), (7.0, 2, "restart")])
    rows = [(ev, mid, recv, reason) for _t, ev, mid, _k, _s, recv, *_rest, reason, _d in merged.journal.rows()]
    assert sorted(rows, key=str) == sorted([
        ("send", 0, None, None), ("deliver", 0, 1, None), ("drop", 0, 3, "loss"), ("drop", 0, 2, "loss"),
        ("send", 1, None, None), ("drop", 1, 2, "crashed"), ("send", 2, None, None),
    ], key=str)
    assert merged.lost_on_wire == 1 and merged.datagrams == 3
    assert [e for _, _, e in merged.faults] == ["crash", "restart"]


def _run_dir(path, delta, until, final):
    path.mkdir()
    sync = {"delta_s": delta, "t_star": [10.0, 10.0 + delta], "t_b": [5.0, 6.0], "convergence_s": 10.0 + delta,
            "concluded": 2, "messages_until_convergence": until}
    messages = {"sent": sum(until.values()) + 3, "delivery_ratio": 1.0,
                "latency_s": {"p50": 0.01, "p95": 0.02, "p99": 0.03, "mean": 0.01, "max": 0.03},
                "by_kind": {k: {"sent": v + 1} for k, v in until.items()}}
    (path / "summary.json").write_text(json.dumps({"seed": 0, "robots": 2, "duration_s": 20, "wall_time_s": 1,
                                                   "real_time_factor": 20, "t_gt_s": 1.0, "segments": [],
                                                   "sync": sync, "messages": messages}))
    header = "time_s,robot,s_aggregation,s_cyclic_pursuit,s_dispersal\n"
    (path / "beliefs.csv").write_text(header + "".join(f"1.0,{r},{final[r]}\n" for r in range(2)))


def test_compare_sets_two_runs_side_by_side(tmp_path, capsys):
    _run_dir(tmp_path / "a", 0.2, {"gossip": 100, "state": 20}, ["1,0,0", "1,0,0"])
    _run_dir(tmp_path / "b", 0.5, {"gossip": 110, "state": 20}, ["1,0,0", "0,0,0"])
    rows = row_map(compare_runs(tmp_path / "a", tmp_path / "b"))
    assert math.isclose(rows["delta"].diff, 0.3)
    assert rows["until convergence"].a == 120 and math.isclose(rows["until convergence"].rel, 10 / 120)
    assert rows["gossip sent"].b == 111
    assert rows["final s"].a == "aggregation x2" and rows["final s"].b == "aggregation x1, none x1"
    code, out, _ = cli(["compare", str(tmp_path / "a"), str(tmp_path / "b")], capsys)
    assert code == 0 and "delta" in out and "+8.3%" in out and "differs" in out
    code, out, _ = cli(["compare", str(tmp_path / "a"), str(tmp_path / "b"), "--json"], capsys)
    assert code == 0 and json.loads(out)[0]["name"] == "delta"
    code, _, err = cli(["compare", str(tmp_path / "a"), str(tmp_path / "nope")], capsys)
    assert code == 2 and "summary.json" in err
