"""The conformance kit's per-event checks, run on what each live robot handled.

Every live robot logs each event its protocol handled (local time, the event, the belief changes and
broadcasts it caused; :mod:`.log`). :func:`check_logs` replays each robot's events, in order, into a fresh
instance hosted by the same ``ProtocolHost``, through the checks the kit's driver applies
(``syncsbc.testing``): actions well formed (the host's one rule) and message sizes declared
(``check_message``), the view well formed and equal to the reported beliefs (``check_view``), the
protocol class's own ``INVARIANTS``, and the shipped components' specifications (``SpecObserver``);
and it checks that the replay reproduces the live run (``deterministic``: the same belief changes
and broadcasts as the robot logged). Restarts are replayed as they happened: with the state restored from the robot's
checkpoint (the state after the number of events the boot record names), a fresh instance, or (one
process for all) the host's own restart.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..host import ProtocolError, ProtocolHost
from ..protocols.base import (
    InternalBeliefChanged, MessageReceived, PredictionReady, Started, SyncBeliefChanged, TimerFired,
)
from ..testing.driver import check_message, check_view
from ..testing.specs import SpecObserver
from .codec import decode
from .log import log_path, read_log
from .robot import outcome


@dataclass
class Violation:
    robot: int
    local_s: float
    check: str
    message: str

    def __str__(self) -> str:
        return f"robot {self.robot} at local t={self.local_s:.6g} s: {self.check}: {self.message}"


@dataclass
class InvariantReport:
    events: int = 0  #: events replayed, all robots
    violations: list[Violation] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.violations

    def to_json(self) -> dict:
        return {"events": self.events, "violations": [str(v) for v in self.violations]}


class _Clock:
    """The replay host's scheduler: 'now' is the logged local time; timers are never fired from here."""

    t = 0.0

    def now(self) -> float:
        return self.t

    def call_later(self, delay_s: float, fn) -> None:
        return None


def _event(kind: str, payload):
    if kind == "predict":
        return PredictionReady(np.asarray(payload, dtype=float))
    if kind == "message":
        return MessageReceived(decode(bytes.fromhex(payload))[1])
    if kind == "timer":
        return TimerFired(payload)
    return None  # started: the host's boot or restart


def check_robot(records: list[list], robot: int, factory: Callable[[int], object], n_classes: int,
                max_violations: int = 10) -> tuple[int, list[Violation]]:
    """(events replayed, violations) of one robot's log records."""
    wanted = {rec[4] for rec in records if rec[0] == "boot" and rec[4] is not None}
    snapshots: dict[int, object] = {}
    clock = _Clock()
    host = ProtocolHost(factory(robot), scheduler=clock, broadcast=lambda m: None, check_message=check_message,
                        factory=factory)
    spec = SpecObserver()
    zero = (False,) * n_classes
    b, s = zero, zero
    start = "boot"
    count = 0
    out: list[Violation] = []
    if 0 in wanted:
        snapshots[0] = copy.deepcopy(host.protocol)
    for rec in records:
        kind = rec[0]
        if kind == "boot":
            if rec[2] == 0:
                start = "boot"
            elif rec[4] is not None:
                start = ("restore", rec[4])
            else:
                start = "fresh"
            continue
        if kind == "restart":
            start = "keep" if rec[2] else "fresh"
            continue
        if kind != "ev":
            continue
        _, local, ev_kind, payload, logged = rec
        clock.t = local
        event = _event(ev_kind, payload)
        proto = host.protocol
        try:
            if event is None:
                if start == "boot":
                    before = proto.view()
                    actions = host.boot()
                else:
                    host.booted, host.down = True, True
                    if isinstance(start, tuple):
                        host.protocol = copy.deepcopy(snapshots[start[1]])
                        keep = True
                    else:
                        keep = start == "keep"
                    if not keep:
                        b, s = zero, zero
                    before = host.protocol.view()
                    actions = host.restart(keep_state=keep)
                start = "keep"
                proto = host.protocol
                event = Started()
            else:
                before = proto.view()
                actions = host.handle(event)
        except ProtocolError as err:
            out.append(Violation(robot, local, err.check, err.reason))
            break
        count += 1
        after = proto.view()
        for a in actions or ():
            if isinstance(a, InternalBeliefChanged):
                b = tuple(bool(x) for x in a.b)
            elif isinstance(a, SyncBeliefChanged):
                s = tuple(bool(x) for x in a.s)
        problems = []
        problem = check_view(after, n_classes, b, s)
        if problem:
            problems.append(("well-formed", problem))
        for inv in getattr(type(proto), "INVARIANTS", ()):
            try:
                reason = inv(proto, local, before, after, event, actions)
            except Exception as exc:  # noqa: BLE001
                reason = f"raised {exc!r}"
            if reason:
                problems.append(("invariants", f"{getattr(inv, '__name__', inv)}: {reason}"))
        found = spec(robot, proto, local, before, after, event, actions)
        if found:
            problems.append(found)
        if outcome(actions) != logged:
            problems.append(("deterministic", f"the replay of {type(event).__name__} differs from the live run"))
        out.extend(Violation(robot, local, c, m) for c, m in problems)
        if len(out) >= max_violations:
            break
        if count in wanted:
            snapshots[count] = copy.deepcopy(host.protocol)
    return count, out


def check_logs(work_dir: str | Path, n_robots: int, factory: Callable[[int], object], n_classes: int) -> InvariantReport:
    """Replay every robot's log of ``work_dir`` through the kit's checks."""
    report = InvariantReport()
    for r in range(n_robots):
        events, violations = check_robot(list(read_log(log_path(work_dir, r))), r, factory, n_classes)
        report.events += events
        report.violations.extend(violations)
    return report
