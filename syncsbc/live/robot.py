"""One live robot: its protocol stack in the project's ProtocolHost, on real time and a UDP socket.

:class:`LiveRobot` wires, for one robot, what the simulator's on-board pipeline wires for all: the
host (``syncsbc.host.ProtocolHost``, the robot's clock from the fault timeline), the radio
(:mod:`.radio`), the recorded predictions replayed at their times (:mod:`.recording`) and the robot's
log (:mod:`.log`). Run it in an asyncio loop with :meth:`start`; several robots may share one loop
(``--mode asyncio``), or each runs in its own process (``python -m syncsbc.live.robot``, reading its
:class:`RobotPlan` as JSON on stdin, its socket inherited as a file descriptor or, for a restart,
bound when it goes).

A process started again after a SIGKILL (incarnation > 0) comes back at once, as a restart: with the
state its last checkpoint holds (``keep_state``; when a restart with state is planned the robot pickles
its protocol after an event at most every ``CHECKPOINT_S``) or a fresh stack.
"""

from __future__ import annotations

import asyncio
import json
import os
import pickle
import signal
import socket
import sys
from dataclasses import asdict, dataclass, field
from functools import partial
from pathlib import Path

import numpy as np

from ..core.classes import CLASSES
from ..core.rng import RandomStreams
from ..host import ProtocolHost
from ..net.faults import FaultTimeline
from ..protocols.base import (
    Broadcast, InternalBeliefChanged, MessageReceived, PredictionReady, Started, SyncBeliefChanged, TimerFired,
)
from ..protocols.registry import make_stack
from ..scenario import Scenario
from ..scenario.load import scenario_from_dict
from .clock import RealTimeScheduler
from .codec import DecodeError, decode
from .log import RobotLog, read_log
from .radio import LiveRadio
from .recording import Recording
from .trace import PositionTrace


#: Checkpoint period, run seconds: a robot restarted with its state resumes from a state at most this old.
CHECKPOINT_S = 0.25


@dataclass
class RobotPlan:
    """Everything one robot process needs, as JSON (times in run seconds, ``t0`` monotonic seconds)."""

    robot: int
    scenario: dict
    search_dirs: list[str]
    recording: str
    work_dir: str
    addresses: list[list]
    t0: float
    scale: float
    duration_s: float
    boot_s: float
    fixed_positions: bool = False
    incarnation: int = 0
    keep_state: bool = True
    checkpoint: bool = False
    fd: int | None = None  #: the inherited socket (process mode)
    durable: bool = True  #: flush every log record (a process that may be SIGKILLed); False: one process for all

    def to_json(self) -> str:
        return json.dumps(asdict(self))


@dataclass
class Shared:
    """What every robot of one process reads once: the scenario, the recording, the fault timeline."""

    scenario: Scenario
    recording: Recording
    faults: FaultTimeline
    trace: PositionTrace
    streams: RandomStreams = field(init=False)

    def __post_init__(self) -> None:
        self.streams = RandomStreams(self.scenario.seed)

    @classmethod
    def of(cls, plan: RobotPlan) -> "Shared":
        sc = scenario_from_dict(plan.scenario, source=f"{plan.recording}/scenario.yaml", search_dirs=plan.search_dirs)
        rec = Recording(Path(plan.recording))
        n = sc.robots.count
        return cls(sc, rec, FaultTimeline(sc.faults, n, RandomStreams(sc.seed)),
                   PositionTrace(rec.robots, n, fixed=plan.fixed_positions))


class LiveRobot:
    """Robot ``plan.robot`` on ``loop``, its socket ``sock``; ``shared`` as read by :meth:`Shared.of`."""

    def __init__(self, plan: RobotPlan, shared: Shared, loop: asyncio.AbstractEventLoop, sock: socket.socket):
        self.plan = plan
        self.robot = r = plan.robot
        self.loop = loop
        self.sock = sock
        sc = shared.scenario
        self.m = len(CLASSES)
        self.sched = RealTimeScheduler(loop, plan.t0, plan.scale)
        self.sched.on_failure = self.stop
        self.log = RobotLog(Path(plan.work_dir) / f"robot-{r}.jsonl", durable=plan.durable)
        self.checkpoint_path = Path(plan.work_dir) / f"robot-{r}.state"
        addresses = [(str(h), int(p)) for h, p in plan.addresses]
        self.radio = LiveRadio(r, plan.incarnation, sc.network, shared.faults, shared.streams, shared.trace, addresses,
                               sock, self.log, self.sched.now, self.sched.call_later)
        self._protocol_config = sc.protocol
        #: events handled over all incarnations, as the log counts them (the checkpoint names this count)
        self.events = sum(1 for rec in read_log(self.log.path) if rec[0] == "ev") if plan.incarnation else 0
        self.host = ProtocolHost(
            self._new_stack(r), scheduler=self.sched, broadcast=self.radio.broadcast,
            clock=shared.faults.clocks[r], factory=self._new_stack, on_view=self._view,
        )
        self.times, self.probs = shared.recording.predictions_of(r)
        self._saved_s = -CHECKPOINT_S
        self._datagram = b""  #: the datagram being delivered (the event log keeps it as it arrived)
        self.done = loop.create_future()

    def _new_stack(self, robot: int) -> "Logged":
        return Logged(make_stack(self._protocol_config, robot, self.m), self._logged)

    # ------------------------------------------------------------------ lifecycle

    def start(self) -> None:
        """Listen, then boot at the boot time (or restart now, incarnation > 0), replay the predictions and
        stop at the run's end."""
        self.sock.setblocking(False)
        self.loop.add_reader(self.sock.fileno(), self._readable)
        plan, sched = self.plan, self.sched
        now = sched.now()
        if plan.incarnation == 0:
            sched.call_at(plan.boot_s, self._boot)
        else:
            sched.call_at(now, self._come_back)
        k = int(np.searchsorted(self.times, now, side="left"))
        if k < len(self.times):
            sched.call_at(self.times[k], partial(self._predict, k))
        sched.call_at(plan.duration_s, self.stop)

    def _boot(self) -> None:
        self.log.write("boot", self.sched.now(), self.plan.incarnation, True, None)
        self.host.boot()

    def _come_back(self) -> None:
        """The first event of a restarted process: Started, with the checkpointed state or a fresh stack."""
        restored = None
        host = self.host
        host.booted, host.down = True, True
        if self.plan.keep_state and self.checkpoint_path.is_file():
            restored, protocol = pickle.loads(self.checkpoint_path.read_bytes())
            host.protocol = Logged(protocol, self._logged)
        self.log.write("boot", self.sched.now(), self.plan.incarnation, bool(self.plan.keep_state), restored)
        host.restart(keep_state=restored is not None)

    def crash(self) -> None:
        """(one process for all robots) The robot goes down: timers dropped, nothing heard until restart."""
        self.log.write("crash", self.sched.now())
        self.host.crash()

    def restart(self, keep_state: bool) -> None:
        self.log.write("restart", self.sched.now(), bool(keep_state))
        self.host.restart(keep_state)

    def stop(self) -> None:
        """End of the run (or told to stop): no more events; the log says so."""
        if self.done.done():
            return
        try:
            self.loop.remove_reader(self.sock.fileno())
        except (ValueError, OSError):
            pass
        failure = self.sched.failure
        if failure is not None:
            self.log.write("fail", self.sched.now(), f"{type(failure).__name__}: {failure}")
        self.log.write("end", self.sched.now())
        self.sched.failure = failure or StopIteration()  # pending callbacks do nothing from now on
        self.done.set_result(failure)

    # ------------------------------------------------------------------ inputs

    def _predict(self, k: int) -> None:
        if k + 1 < len(self.times):
            self.sched.call_at(self.times[k + 1], partial(self._predict, k + 1))
        self.host.handle(PredictionReady(np.asarray(self.probs[k], dtype=float)))

    def _readable(self) -> None:
        while True:
            try:
                data = self.sock.recv(65536)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                return
            self._receive(data)

    def _receive(self, data: bytes) -> None:
        t = self.sched.now()
        try:
            envelope, message = decode(data)
        except DecodeError as exc:
            self.log.write("fail", t, f"undecodable datagram: {exc}")
            return
        reason = self.radio.verdict(envelope, self.host.running, t)
        e = envelope
        if reason == "ghost":
            self.log.write("ghost", t, e.sender, e.incarnation, e.seq, int(e.duplicate))
        elif reason is not None:
            self.log.write("rdrop", t, e.sender, e.incarnation, e.seq, reason, int(e.duplicate))
        else:
            self.log.write("recv", t, e.sender, e.incarnation, e.seq, int(e.duplicate))
            self._datagram = data
            self._guarded(lambda: self.host.deliver(message))

    def _guarded(self, fn) -> None:
        try:
            fn()
        except BaseException as exc:  # noqa: BLE001 - as for a timer: the robot stops with it
            self.sched.failure = exc
            self.stop()

    # ------------------------------------------------------------------ outputs

    def _view(self, robot: int, t_s: float, view) -> None:
        self.log.write("view", t_s, [float(x) for x in view.P], [float(x) for x in view.I],
                       [int(bool(x)) for x in view.b], [int(bool(x)) for x in view.s], float(view.anomaly))

    def _logged(self, local: float, event, actions) -> None:
        """An event the protocol handled (``Logged``): the log's ``ev`` record, then maybe a checkpoint."""
        if isinstance(event, PredictionReady):
            kind, payload = "predict", [float(x) for x in event.p]
        elif isinstance(event, MessageReceived):
            kind, payload = "message", self._datagram.hex()  # as it arrived
        elif isinstance(event, TimerFired):
            kind, payload = "timer", event.name
        elif isinstance(event, Started):
            kind, payload = "started", None
        else:
            kind, payload = type(event).__name__, None
        self.log.write("ev", local, kind, payload, outcome(actions))
        self.events += 1
        now = self.sched.now()
        if self.plan.checkpoint and now - self._saved_s >= CHECKPOINT_S:
            self._saved_s = now
            tmp = self.checkpoint_path.with_suffix(".tmp")
            tmp.write_bytes(pickle.dumps((self.events, self.host.protocol.inner)))
            os.replace(tmp, self.checkpoint_path)


def outcome(actions) -> list:
    """What the log keeps of an event's actions: belief changes in order (["b", bits] / ["s", bits]) and
    the number of broadcasts (["x", n]); the replay of the kit's checks must give the same."""
    out: list = []
    sent = 0
    for a in actions if isinstance(actions, list) else ():
        if isinstance(a, InternalBeliefChanged):
            out.append(["b", [int(bool(x)) for x in a.b]])
        elif isinstance(a, SyncBeliefChanged):
            out.append(["s", [int(bool(x)) for x in a.s]])
        elif isinstance(a, Broadcast):
            sent += 1
    out.append(["x", sent])
    return out


class Logged:
    """A robot's protocol with every event it handles reported to ``report(local_t, event, actions)``;
    everything else is the protocol's own (``inner``)."""

    def __init__(self, inner, report):
        self.inner = inner
        self._report = report
        self.robot_id = inner.robot_id
        self.n_classes = inner.n_classes

    def handle(self, now: float, event):
        actions = self.inner.handle(now, event)
        self._report(now, event, actions)
        return actions

    def view(self):
        return self.inner.view()

    def __getattr__(self, name: str):
        return getattr(self.inner, name)


def _die_with_parent() -> None:
    """Linux: SIGTERM this process when its parent dies (no orphan after a crashed supervisor)."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def main() -> int:
    """One robot process: its plan on stdin's first line, 'ready' on stdout once loaded, then the run's
    start instant on stdin's second line, which is also the signal to go (a restarted robot is started
    ahead and waits here, so it comes back at once; it binds its port itself, the old process being
    dead by then). Runs until the run's end or SIGTERM. Exit 0 (also when stdin closes before the go),
    or 1 on a failure."""
    _die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the supervisor's to handle; it stops us
    plan = RobotPlan(**json.loads(sys.stdin.readline()))
    if os.getppid() == 1:
        return 1
    shared = Shared.of(plan)
    loop = asyncio.new_event_loop()
    print("ready", flush=True)
    line = sys.stdin.readline()
    if not line.strip():
        return 0  # stood down: the restart it waited for never came
    plan.t0 = float(line)
    if plan.fd is not None:
        sock = socket.socket(fileno=plan.fd)
    else:
        from .ports import bind

        host, port = plan.addresses[plan.robot]
        sock = bind(host, int(port))
    robot = LiveRobot(plan, shared, loop, sock)
    loop.add_signal_handler(signal.SIGTERM, robot.stop)
    robot.start()
    failure = loop.run_until_complete(robot.done)
    robot.log.close()
    return 0 if failure is None else 1


if __name__ == "__main__":
    sys.exit(main())
