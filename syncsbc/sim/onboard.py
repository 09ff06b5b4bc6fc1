"""Every robot's on-board pipeline: ToF windows -> classifier -> protocol stack -> actions.

The kernel hands each batch of sensor reads to :meth:`Onboard.on_tof`. Windows that fall due in one
batch are classified together; each prediction reaches its robot's protocol at the time of the
window's last sample. The protocol's actions are carried out here: broadcasts go to the radio
medium, timers become callbacks on the SimPy heap (in the robot's local time, so clock offset and
drift apply), belief changes are logged and a synchronized belief can switch the robot's own
controller through the behavior schedule. Crashes stop a robot's radio, timers and motion; a
restart either keeps its protocol state or starts a fresh one.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable

import numpy as np

from ..learn.dataset import CLASSES
from ..learn.runtime import make_window_classifier
from ..net.faults import FaultTimeline
from ..net.journal import MessageJournal
from ..net.medium import Medium
from ..protocols.base import (
    Broadcast,
    CancelTimer,
    InternalBeliefChanged,
    Message,
    MessageReceived,
    PredictionReady,
    SetTimer,
    Started,
    SyncBeliefChanged,
    TimerFired,
)
from ..protocols.registry import make_stack
from .beliefs import BeliefLog

if TYPE_CHECKING:  # pragma: no cover
    from .kernel import Simulation


class Onboard:
    """The protocol stacks, classifier and radio of all robots of one simulation."""

    def __init__(self, sim: "Simulation"):
        sc = sim.scenario
        self.sim = sim
        self.env = sim.env
        self.n = n = sim.n
        self.classes = CLASSES
        self._class_index = {c: i for i, c in enumerate(CLASSES)}
        if sc.classifier.model != "oracle":
            # In-simulation batches are small (the windows due in one tick); torch's intra-op thread pool
            # then costs far more than it saves (measured 600 ms vs 7.5 ms per window on 2 shared cores).
            import torch

            torch.set_num_threads(1)
        self.classifier = make_window_classifier(
            sc.classifier, n, sc.sensor.rate_hz, sim.streams.generator("classifier")
        )
        self._protocol_config = sc.protocol
        self.stacks = [make_stack(sc.protocol, i, len(CLASSES)) for i in range(n)]
        self.faults = FaultTimeline(sc.faults, n, sim.streams)
        self.journal = MessageJournal()
        w, h = sim.world.width_m, sim.world.height_m
        walls = [((0, 0), (w, 0)), ((w, 0), (w, h)), ((w, h), (0, h)), ((0, h), (0, 0))]
        self.medium = Medium(
            self.env, sc.network, self.faults, sim.streams, n, positions=sim.world.positions,
            deliver=self._deliver, journal=self.journal, obstacles=walls, body_radius_m=sc.robots.radius_m,
        )
        self.down = np.zeros(n, dtype=bool)
        self.booted = np.zeros(n, dtype=bool)  #: the stack has received Started
        self._timers: list[dict[str, object]] = [{} for _ in range(n)]
        self.log = BeliefLog(n, len(CLASSES))

    # ------------------------------------------------------------------ start, faults

    def start(self) -> None:
        """Boot every robot at its seeded boot time and schedule the crash/restart timeline."""
        jitter = self.sim.scenario.control.boot_jitter_s
        boots = self.sim.streams.generator("boot").uniform(0.0, jitter, self.n) if jitter > 0 else np.zeros(self.n)
        for r, t in enumerate(boots.tolist()):
            self._at(t, lambda r=r: self._boot(r))
        for ev in self.faults.crash_events:
            self._at(ev.time_s, lambda ev=ev: self._crash(ev.robot) if ev.crashed else self._restart(ev.robot, ev.keep_state))

    def _boot(self, robot: int) -> None:
        self.booted[robot] = True
        self._dispatch(robot, Started())

    def _crash(self, robot: int) -> None:
        self.down[robot] = True
        self.medium.set_crashed(robot, True)
        self._timers[robot].clear()
        self.classifier.reset(np.array([robot]))
        self.log.event(self.env.now, robot, "crash")

    def _restart(self, robot: int, keep_state: bool) -> None:
        self.down[robot] = False
        self.medium.set_crashed(robot, False)
        if not keep_state:
            self.stacks[robot] = make_stack(self._protocol_config, robot, len(self.classes))
        self.log.event(self.env.now, robot, "restart")
        self._dispatch(robot, Started())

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

    def _truth(self, robots: np.ndarray) -> np.ndarray:
        """Each robot's true class index while the current segment has converged, else -1 (oracle input)."""
        if not self.sim.in_behavior:
            return np.full(len(robots), -1, dtype=np.int64)
        ctrls = self.sim.schedule.controllers(self.env.now)
        return np.array([self._class_index.get(ctrls[r].behavior, -1) for r in robots.tolist()], dtype=np.int64)

    def _deliver(self, receiver: int, message: Message) -> None:
        self._dispatch(receiver, MessageReceived(message))

    # ------------------------------------------------------------------ the protocol

    def _at(self, t_s: float, fn: Callable[[], None]) -> None:
        """Run ``fn`` at simulated time ``t_s`` (now if ``t_s`` has passed)."""
        ev = self.env.timeout(max(0.0, t_s - self.env.now))
        ev.callbacks.append(lambda _ev: fn())

    def _dispatch(self, robot: int, event) -> None:
        if self.down[robot] or not self.booted[robot]:
            return
        now_local = self.faults.local_time(robot, self.env.now)
        actions = self.stacks[robot].handle(now_local, event)
        changed = isinstance(event, PredictionReady)
        for a in actions:
            if isinstance(a, Broadcast):
                self.medium.broadcast(robot, a.message)
            elif isinstance(a, SetTimer):
                self._set_timer(robot, a.name, a.delay_s)
            elif isinstance(a, CancelTimer):
                self._timers[robot].pop(a.name, None)
            elif isinstance(a, InternalBeliefChanged):
                changed = True
            elif isinstance(a, SyncBeliefChanged):
                changed = True
                self._sync_changed(robot, a.s)
        if changed:
            self.log.record(self.env.now, robot, self.stacks[robot].view())

    def _set_timer(self, robot: int, name: str, delay_local_s: float) -> None:
        token = object()
        self._timers[robot][name] = token
        delay = self.faults.global_delay(robot, max(0.0, float(delay_local_s)))

        def fire(_ev, robot=robot, name=name, token=token) -> None:
            if self._timers[robot].get(name) is token:
                del self._timers[robot][name]
                self._dispatch(robot, TimerFired(name))

        self.env.timeout(delay).callbacks.append(fire)

    def _sync_changed(self, robot: int, s: tuple[bool, ...]) -> None:
        on = [self.classes[k] for k, bit in enumerate(s) if bit]
        self.sim.schedule.on_sync_belief(robot, on[0] if len(on) == 1 else None, self.env.now)

    # ------------------------------------------------------------------ results

    def belief_series(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(times (T,), b (N, T, M), s (N, T, M)): every robot's beliefs as step functions on one time grid."""
        rows = self.log.array()
        m = len(self.classes)
        times = np.unique(rows[:, 0]) if len(rows) else np.zeros(0)
        b = np.zeros((self.n, len(times), m), dtype=bool)
        s = np.zeros((self.n, len(times), m), dtype=bool)
        for r in range(self.n):
            mine = rows[rows[:, 1] == r]
            if not len(mine):
                continue
            # index of each grid time's latest row of this robot (-1 before its first row)
            k = np.searchsorted(mine[:, 0], times, side="right") - 1
            ok = k >= 0
            b[r, ok] = mine[k[ok], 2 + 2 * m : 2 + 3 * m] > 0.5
            s[r, ok] = mine[k[ok], 2 + 3 * m : 2 + 4 * m] > 0.5
        return times, b, s

    def finish(self, result) -> None:
        """Add messages.csv, beliefs.csv and the ``messages``, ``sync`` and ``groups`` summary blocks to ``result``."""
        from ..measure.groups import group_series, groups_block
        from ..measure.messages import summarize
        from ..measure.sync import sync_metrics

        sc = self.sim.scenario
        result.extra_files["messages.csv"] = self.journal.write_csv
        result.extra_files["beliefs.csv"] = self.log.to_csv(self.classes).encode("utf-8")
        result.summary["protocol"] = sc.protocol.stack
        result.summary["messages"] = summarize(self.journal, sc.duration_s, self.n)
        times, b, s = self.belief_series()
        sent = self.journal.messages
        send_t = np.array([m[0] for m in sent], dtype=float)
        kinds = [m[2] for m in sent]
        nbytes = [m[3] for m in sent]
        blocks = []
        for seg in result.segments:
            if seg.t_gt_s is None or seg.behavior not in self._class_index or not len(times):
                blocks.append({"behavior": seg.behavior, "start_s": seg.start_s, "t_gt_s": None, "concluded": 0,
                               "n_robots": self.n, "delta_s": None})
                continue
            in_seg = (send_t >= seg.start_s) & (send_t < seg.end_s)
            metrics = sync_metrics(
                times, b, s, seg.t_gt_s, self._class_index[seg.behavior], t_end=seg.end_s,
                message_times=send_t[in_seg], message_kinds=[k for k, keep in zip(kinds, in_seg) if keep],
                message_bytes=[x for x, keep in zip(nbytes, in_seg) if keep],
            ).to_dict()
            blocks.append({"behavior": seg.behavior, "start_s": seg.start_s, **metrics})
        first = blocks[0] if blocks else {}
        result.summary["sync"] = {**first, "segments": blocks}
        g_times, g_counts = group_series(result.robots, self.n, sc.network.radius_m)
        result.summary["groups"] = groups_block(g_times, g_counts, sc.network.radius_m, first.get("t_gt") if first else None)
        if self.log.events:
            result.summary["robot_faults"] = [{"time_s": t, "robot": r, "event": e} for t, r, e in self.log.events]
