"""The robots' logs of a live run merged into the simulator's structures: one journal, one belief log.

Each robot logged what it saw (:mod:`.log`): its sends and the copies it stopped, handed to UDP,
received or dropped. :func:`merge` gives every message an id in send order and accounts for every
copy exactly once, as the simulator's journal does: delivered, or dropped for one reason. A copy
that was due but never arrived is a drop too: ``crashed`` when its receiver was down meanwhile, or
its sender went down before the latency had passed (the copy never left), and ``loss`` otherwise (a
datagram the real network lost). A copy still in flight when the run ended has no outcome, as in the
simulator. Times are run seconds on the machine's one monotonic clock, so a
latency is the receiver's time minus the sender's.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.message_events import DELIVER, DROP, SEND
from ..net.journal import MessageJournal
from ..pipeline.beliefs import BeliefLog
from ..protocols.base import ProtocolView
from .log import log_path, read_log

#: How long after its hand-over to UDP a copy still counts as in flight, real seconds (loopback: far less).
IN_FLIGHT_S = 1.0


@dataclass
class Merged:
    """A live run's journal, belief log and robot faults, and what the logs said besides."""

    journal: MessageJournal
    beliefs: BeliefLog
    faults: list[tuple[float, int, str]] = field(default_factory=list)  #: (time s, robot, crash | restart)
    failures: list[tuple[int, float, str]] = field(default_factory=list)  #: (robot, time s, text)
    lost_on_wire: int = 0  #: copies handed to UDP that never arrived while their receiver was up
    datagrams: int = 0  #: copies handed to UDP (duplicates included)
    ended: list[bool] = field(default_factory=list)  #: whether each robot's last incarnation reached the end


def _down(intervals: list[tuple[float, float]], a: float, b: float) -> bool:
    return any(lo <= b and a <= hi for lo, hi in intervals)


def merge(work_dir: str | Path, n_robots: int, n_classes: int, duration_s: float, scale: float,
          faults: list[tuple[float, int, str]] | None = None) -> Merged:
    """Merge ``robot-<i>.jsonl`` of ``work_dir``. ``faults`` are the supervisor's kills and restarts
    (process mode); in one-process mode the robots log their own."""
    sends: dict[tuple, tuple] = {}  # (sender, inc, seq) -> (t, kind, bytes, candidates)
    dropped_at_send: dict[tuple, set[int]] = {}
    events: list[tuple] = []  # (t, order, code, key, receiver, dup)
    tx: dict[tuple, float] = {}  # (key, receiver, dup) -> hand-over time
    seen: set[tuple] = set()
    rows: list[tuple[float, int, list]] = []
    merged = Merged(MessageJournal(), BeliefLog(n_robots, n_classes))
    robot_faults = list(faults or [])
    for r in range(n_robots):
        ended = False
        for rec in read_log(log_path(work_dir, r)):
            kind = rec[0]
            if kind == "send":
                _, t, inc, seq, mkind, nbytes, cand = rec
                sends[(r, inc, seq)] = (t, mkind, nbytes, cand)
            elif kind == "drop":
                _, t, inc, seq, reason, recv = rec
                key = (r, inc, seq)
                dropped_at_send.setdefault(key, set()).update(recv)
                for j in recv:
                    events.append((t, 1, DROP[reason], key, j, False))
            elif kind == "tx":
                _, t, inc, seq, group, dup = rec
                merged.datagrams += len(group)
                for j in group:
                    tx[((r, inc, seq), j, bool(dup))] = t
            elif kind in ("recv", "rdrop", "ghost"):
                t, sender, inc, seq = rec[1:5]
                key = (sender, inc, seq)
                dup = bool(rec[-1])
                seen.add((key, r, dup))
                if kind == "recv":
                    events.append((t, 1, DELIVER, key, r, dup))
                elif kind == "rdrop":
                    events.append((t, 1, DROP[rec[5]], key, r, dup))
            elif kind == "view":
                rows.append((rec[1], r, rec[2:]))
            elif kind in ("crash", "restart"):
                robot_faults.append((rec[1], r, kind))
            elif kind == "fail":
                merged.failures.append((r, rec[1], rec[2]))
            elif kind == "boot":
                ended = False
            elif kind == "end":
                ended = True
        merged.ended.append(ended)
    robot_faults.sort()
    merged.faults = robot_faults
    downs: list[list[tuple[float, float]]] = [[] for _ in range(n_robots)]
    open_at: dict[int, float] = {}
    for t, r, what in robot_faults:
        if what == "crash":
            open_at[r] = t
        elif r in open_at:
            downs[r].append((open_at.pop(r), t))
    for r, t in open_at.items():
        downs[r].append((t, float("inf")))
    slack = IN_FLIGHT_S * scale
    for key, (t, _kind, _bytes, cand) in sends.items():
        stopped = dropped_at_send.get(key, set())
        for j in cand:
            if j in stopped or (key, j, False) in seen:
                continue
            t_tx = tx.get((key, j, False))
            if t_tx is None:
                if _down(downs[key[0]], t, duration_s):
                    events.append((t, 1, DROP["crashed"], key, j, False))  # the sender went down first
                # else still in flight when the run ended: no outcome, as in the simulator
            elif t_tx + slack >= duration_s and not _down(downs[j], t, t_tx + slack):
                continue  # handed over just before the end: in flight when the run ended
            elif _down(downs[j], t, t_tx + slack):
                events.append((t_tx, 1, DROP["crashed"], key, j, False))
            else:
                merged.lost_on_wire += 1
                events.append((t_tx, 1, DROP["loss"], key, j, False))
    for (key, j, dup), t_tx in tx.items():
        if dup and (key, j, True) not in seen and t_tx + slack < duration_s:
            reason = "crashed" if _down(downs[j], t_tx, t_tx + slack) else "loss"
            merged.lost_on_wire += reason == "loss"
            events.append((t_tx, 1, DROP[reason], key, j, True))
    order = sorted(sends, key=lambda k: (sends[k][0], k))
    for key in order:
        events.append((sends[key][0], 0, SEND, key, -1, False))
    events.sort(key=lambda e: (e[0], e[1], e[3], e[4]))
    journal = merged.journal
    mids: dict[tuple, int] = {}
    for t, _o, code, key, j, dup in events:
        if code == SEND:
            _t, mkind, nbytes, _c = sends[key]
            mids[key] = journal.send(t, key[0], mkind, nbytes)
        elif key in mids:
            journal.record(t, code, mids[key], (j,), dup)
    rows.sort(key=lambda x: (x[0], x[1]))
    for t, r, (p, i, b, s, anomaly) in rows:
        merged.beliefs.record(t, r, ProtocolView(np.asarray(p), np.asarray(i), np.asarray(b), np.asarray(s), anomaly))
    for t, r, what in robot_faults:
        merged.beliefs.event(t, r, what)
    return merged
