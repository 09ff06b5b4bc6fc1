"""Every robot's on-board pipeline: ToF windows -> classifier -> protocol stack -> actions.

The kernel hands each batch of sensor reads to :meth:`Onboard.on_tof`. Windows that fall due in one
batch are classified together; each prediction reaches its robot's protocol at the time of the
window's last sample. Each robot's protocol runs in a ``syncsbc.host.ProtocolHost`` that carries
its actions out: broadcasts go to the radio medium, timers become callbacks on the SimPy heap (in the
robot's local time, so clock offset and drift apply), belief changes are logged and a synchronized
belief can switch the robot's own controller (the ``on_sync`` port). Crashes stop a robot's radio, timers and motion (the ``halted``
port); a restart either keeps its protocol state or starts a fresh one.

Onboard builds nothing: :func:`syncsbc.pipeline.build.build_onboard` makes its parts and wires it.
"""

from __future__ import annotations

from functools import partial
from typing import Any, Callable, Sequence

import numpy as np
import simpy

from ..net.faults import FaultTimeline
from ..net.medium import Medium
from ..host import ProtocolHost, SimPyScheduler
from ..protocols.base import Message, MessageReceived, PredictionReady
from .beliefs import BeliefLog


class Onboard:
    """The protocol stacks, classifier and radio of all robots of one simulation.

    Ports (all given, none built here):

    * ``env``: the SimPy environment (simulated time ``env.now``, s; events on its heap);
    * ``classes``: the class names, in probability-vector order;
    * ``classifier``: the window classifier of all robots (``push_many``, ``flush``, ``reset``);
    * ``stacks``: each robot's protocol stack; ``new_stack(robot)`` a fresh one (a restart without state);
    * ``medium``: the radio (``broadcast``, ``set_crashed``); it delivers through :meth:`deliver`;
    * ``faults``: the fault timeline (crash events, each robot's clock);
    * ``log``: the belief log the robots' beliefs and crashes are recorded in;
    * ``truth(robots)``: each robot's true class index now, or -1 (the oracle classifier's input);
    * ``on_sync(robot, behavior or None, now_s)``: the robot's synchronized belief names one behavior
      (or none), which may switch its controller;
    * ``halted``: (N,) bool array, written here: a crashed robot's motors are off;
    * ``boot_times_s``: (N,) when each robot's stack starts, s.
    """

    def __init__(
        self,
        *,
        env: simpy.Environment,
        classes: tuple[str, ...],
        classifier: Any,
        stacks: list[Any],
        new_stack: Callable[[int], Any],
        medium: Medium,
        faults: FaultTimeline,
        log: BeliefLog,
        truth: Callable[[np.ndarray], np.ndarray],
        on_sync: Callable[[int, str | None, float], None],
        halted: np.ndarray,
        boot_times_s: Sequence[float],
    ):
        self.env = env
        self.n = n = len(stacks)
        self.classes = tuple(classes)
        self.classifier = classifier
        self.stacks = stacks
        self._new_stack = new_stack
        self.medium = medium
        self.faults = faults
        self.log = log
        self._truth = truth
        self._on_sync = on_sync
        self.down = halted  #: the kernel's halted mask: robots that are crashed
        self.booted = np.zeros(n, dtype=bool)  #: the stack has received Started
        self.boot_times_s = np.asarray(boot_times_s, dtype=float)
        self.scheduler = SimPyScheduler(env)
        #: each robot's protocol host: timers in its local time, the one action rule
        self.hosts = [self._host(r, stack) for r, stack in enumerate(stacks)]

    # ------------------------------------------------------------------ start, faults

    def start(self) -> None:
        """Boot every robot at its boot time and schedule the crash/restart timeline (call before the run)."""
        for r, t in enumerate(self.boot_times_s.tolist()):
            self._at(t, lambda r=r: self._boot(r))
        for ev in self.faults.crash_events:
            self._at(ev.time_s, lambda ev=ev: self._crash(ev.robot) if ev.crashed else self._restart(ev.robot, ev.keep_state))

    def _boot(self, robot: int) -> None:
        self.booted[robot] = True
        self.hosts[robot].boot()

    def _crash(self, robot: int) -> None:
        self.down[robot] = True
        self.medium.set_crashed(robot, True)
        self.hosts[robot].crash()
        self.classifier.reset(np.array([robot]))
        self.log.event(self.env.now, robot, "crash")

    def _restart(self, robot: int, keep_state: bool) -> None:
        self.down[robot] = False
        self.medium.set_crashed(robot, False)
        self.log.event(self.env.now, robot, "restart")
        host = self.hosts[robot]
        host.restart(keep_state)
        self.stacks[robot] = host.protocol

    # ------------------------------------------------------------------ inputs

    def on_tof(self, robots: np.ndarray, times_s: np.ndarray, tof_m: np.ndarray) -> None:
        """A batch of sensor reads (the kernel's tof listener). Classifies every window due, in one batch."""
        up = ~self.down[robots]
        if not up.all():
            robots, times_s, tof_m = robots[up], times_s[up], tof_m[up]
        if robots.size == 0:
            return
        truth = self._truth(robots)
        due = self.classifier.push_many(robots, tof_m, times_s, truth)
        if due.size == 0:
            return
        pred = self.classifier.flush()
        for r, p, t in zip(pred.robots.tolist(), pred.probs, pred.times_s.tolist()):
            self._at(t, lambda r=r, p=np.asarray(p, dtype=float): self._dispatch(r, PredictionReady(p)))

    def deliver(self, receiver: int, message: Message) -> None:
        """A message the medium delivers to ``receiver`` now."""
        self._dispatch(receiver, MessageReceived(message))

    # ------------------------------------------------------------------ the protocol

    def _at(self, t_s: float, fn: Callable[[], None]) -> None:
        """Run ``fn`` at simulated time ``t_s`` (now if ``t_s`` has passed)."""
        ev = self.env.timeout(max(0.0, t_s - self.env.now))
        ev.callbacks.append(lambda _ev: fn())

    def _host(self, robot: int, stack) -> ProtocolHost:
        """Robot ``robot``'s host: SimPy time, its fault-timeline clock, the medium, the belief log."""
        return ProtocolHost(
            stack, scheduler=self.scheduler, broadcast=partial(self.medium.broadcast, robot),
            clock=self.faults.clocks[robot],
            factory=self._new_stack, on_sync=self._sync_changed, on_view=self._log_view,
        )

    def _log_view(self, robot: int, t_s: float, view) -> None:
        self.log.record(t_s, robot, view)

    def _dispatch(self, robot: int, event) -> None:
        self.hosts[robot].handle(event)

    def _sync_changed(self, robot: int, t_s: float, s: tuple[bool, ...]) -> None:
        on = [self.classes[k] for k, bit in enumerate(s) if bit]
        self._on_sync(robot, on[0] if len(on) == 1 else None, t_s)
