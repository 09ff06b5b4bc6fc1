"""The simulation kernel: physics, sensing and time.

``Kernel`` owns a SimPy ``Environment`` and one process, the physics tick, which every
``physics.dt_s`` seconds (1) samples swarm metrics and robot rows due at this tick, (2) computes in
one vectorized call every sensor read that falls due before the next tick (the world only changes
at ticks, so each read keeps its own timestamp and sees the current state), (3) runs each robot's
control update due in that interval on the latest reading it had at that moment, and (4) applies
the commands decided in the previous interval and steps the world. Commands therefore take effect
at the first tick after the control update (a causal delay below one tick).

The kernel knows nothing of classifiers, protocols or radio. Other components (the on-board pipeline
of :mod:`syncsbc.pipeline`) attach from outside through three ports: they schedule their own events
on ``env`` (before :meth:`Kernel.run` for events at time 0), receive every batch of sensor reads as a
``tof_listeners`` entry, and stop robots by setting their entries of ``halted``.

Random streams: ``placement``, ``actuation/i``, ``sensor_noise/i``, ``sensor_phase``,
``control_phase`` from one root seed (see :mod:`syncsbc.core.rng`).
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np
import simpy

from ..core.rng import RandomStreams
from ..measure.bands import load_bands
from ..measure.convergence import ConvergenceDetector
from ..measure.metrics import swarm_metrics
from ..scenario import Scenario
from .placement import initial_poses
from .recorder import Recorder
from .result import RunResult
from .schedule import BehaviorSchedule
from .sensors import TofSensor
from .world import World

ProgressFn = Callable[[float, float], None]


class Kernel:
    """The physical part of one run of a scenario: world, sensors, controllers, ground truth. Build it,
    attach components, then call :meth:`run` once."""

    def __init__(self, scenario: Scenario):
        self.scenario = sc = scenario
        self.n = n = sc.robots.count
        self.streams = RandomStreams(sc.seed)
        self.env = simpy.Environment()
        poses = initial_poses(sc.arena, sc.robots, self.streams.generator("placement"))
        self.world = World(
            sc.arena, sc.robots, sc.physics, poses, [self.streams.generator("actuation", i) for i in range(n)]
        )
        self.sensor = TofSensor(sc.sensor, self.world, [self.streams.generator("sensor_noise", i) for i in range(n)])
        self.schedule = BehaviorSchedule(sc.behavior, n)
        self.detect_below_m = sc.behavior.detection.effective_m
        self.detect_robots_only = sc.behavior.detection.targets == "robots"

        self.read_period_s = 1.0 / sc.sensor.rate_hz
        self.control_period_s = 1.0 / sc.control.rate_hz
        dt = sc.physics.dt_s
        self._one_event_per_tick = self.read_period_s >= dt and self.control_period_s >= dt
        self.next_read_s = self.streams.generator("sensor_phase").uniform(0.0, self.read_period_s, n)
        self.next_control_s = self.streams.generator("control_phase").uniform(0.0, self.control_period_s, n)
        self.tof_m = np.full(n, sc.sensor.range_m)
        self.detected = np.zeros(n, dtype=bool)
        self.cmd_v = np.zeros(n)
        self.cmd_w = np.zeros(n)
        # The same numbers as 0-d arrays, which numpy combines with small arrays faster than Python floats.
        self._read_period = np.array(self.read_period_s)
        self._control_period = np.array(self.control_period_s)
        self._detect_below = np.array(self.detect_below_m)

        self.bands = load_bands(sc.metrics.bands)
        self.recorder = Recorder(sc, n)
        self._detector = self._new_detector(0)
        self._segment_step = 0
        #: Called as fn(robots, times_s, tof_m) for every batch of sensor reads (on-board pipelines hook here).
        self.tof_listeners: list[Callable[[np.ndarray, np.ndarray, np.ndarray], None]] = []
        #: (N,) bool: robots whose motors are off (a crashed robot). Their commands are applied as zero from
        #: the next tick on. Components write into this array; they do not replace it.
        self.halted = np.zeros(n, dtype=bool)

    # ------------------------------------------------------------------ ground truth

    def _new_detector(self, step: int) -> ConvergenceDetector | None:
        behavior = self.schedule.behavior_of_step(step)
        if behavior is None or behavior not in self.bands.behaviors:
            return None
        return ConvergenceDetector(self.bands, behavior, hold_s=self.scenario.metrics.hold_s)

    def _track_segments(self, now: float) -> None:
        """Start a new ground-truth segment when the first robot enters a later schedule step."""
        lead = int(self.schedule.step_of.max())
        if lead > self._segment_step:
            self.recorder.end_segment(now, self._detector)
            self._segment_step = lead
            self._detector = self._new_detector(lead)
            self.recorder.start_segment(now, lead, self.schedule)

    @property
    def in_behavior(self) -> bool:
        """Whether the swarm shows the current segment's behavior: converged, or inside its bands right now."""
        d = self._detector
        return d is not None and (d.t_gt_s is not None or d.inside_since_s is not None)

    @property
    def converged(self) -> bool:
        """Whether the current segment's ground-truth convergence has been established (known online)."""
        return self._detector is not None and self._detector.t_gt_s is not None

    # ------------------------------------------------------------------ the tick

    def _sense_and_control(self, t1: float) -> None:
        """Every sensor read and control update due before ``t1``, in time order per robot.

        A robot whose control update comes before its read in this interval decides on its previous
        reading. Reads of all robots due together are computed in one vectorized call.
        """
        if not self._one_event_per_tick:
            self._sense_and_control_general(t1)
            return
        # Each robot has at most one read and one control update in this interval.
        read_due = self.next_read_s < t1
        ctrl_due = self.next_control_s < t1
        early = ctrl_due & read_due
        early &= self.next_control_s < self.next_read_s
        robots = early.nonzero()[0]
        if robots.size:
            self._control(robots)
        robots = read_due.nonzero()[0]
        if robots.size:
            self._read(robots)
        ctrl_due ^= early  # the late ones: early ones are due too
        robots = ctrl_due.nonzero()[0]
        if robots.size:
            self._control(robots)

    def _sense_and_control_general(self, t1: float) -> None:
        """The same for any rates: repeat until nothing is due, earliest event of each robot first."""
        while True:
            read_due = self.next_read_s < t1
            ctrl_due = self.next_control_s < t1
            if not (read_due.any() or ctrl_due.any()):
                return
            first = ctrl_due & (~read_due | (self.next_control_s < self.next_read_s))
            if first.any():
                self._control(np.flatnonzero(first))
            reads = (self.next_read_s < t1) & (self.next_read_s <= self.next_control_s)
            if reads.any():
                self._read(np.flatnonzero(reads))

    def _control(self, robots: np.ndarray) -> None:
        self.cmd_v[robots], self.cmd_w[robots] = self.schedule.commands(self.env.now, self.detected[robots], robots)
        self.next_control_s[robots] += self._control_period

    def _read(self, robots: np.ndarray) -> None:
        times = self.next_read_s[robots]
        if self.detect_robots_only:
            d, hit = self.sensor.read(robots, return_hit=True)
            self.detected[robots] = (d < self._detect_below) & (hit >= 0)
        else:
            d = self.sensor.read(robots)
            self.detected[robots] = d < self._detect_below
        self.recorder.tof(robots, times, d)
        for listener in self.tof_listeners:
            listener(robots, times, d)
        self.tof_m[robots] = d
        self.next_read_s[robots] = times + self._read_period

    def _physics(self, until_s: float, progress: ProgressFn | None):
        dt = self.scenario.physics.dt_s
        k = 0
        last_progress = -1.0
        while True:
            now = k * dt
            switched = self.schedule.advance(now)
            if switched:
                self._track_segments(now)
            self._sample(now)
            if now >= until_s - 1e-9:
                return
            halted = self.halted
            if halted.any():
                self.world.set_commands(np.where(halted, 0.0, self.cmd_v), np.where(halted, 0.0, self.cmd_w))
            else:
                self.world.set_commands(self.cmd_v, self.cmd_w)
            t1 = (k + 1) * dt
            self._sense_and_control(t1)
            self.world.step()
            k += 1
            if progress is not None and now - last_progress >= 1.0:
                progress(now, until_s)
                last_progress = now
            yield self.env.timeout(t1 - self.env.now)

    def _sample(self, now: float) -> None:
        rec = self.recorder
        if rec.metrics_due(now):
            values = swarm_metrics(self.world.positions(), self.world.velocities(), self.world.width_m, self.world.height_m)
            if self._detector is not None:
                self._detector.update(now, values)
            rec.metrics(now, values)
        if rec.robots_due(now):
            v, w = self.world.commanded()
            rec.robots(now, self.world.positions(), self.world.headings(), v, w, self.tof_m, self.detected)

    # ------------------------------------------------------------------ run

    def run(self, progress: ProgressFn | None = None) -> RunResult:
        """Simulate ``duration_s`` seconds and return the result (nothing is written to disk)."""
        self.start(progress)
        self.advance(self.end_s)
        return self.finish()

    # The same run in pieces, for a caller that steps several kernels in turn (a lockstep sweep):
    # start(), advance(t) with rising t up to end_s, finish(). Pausing between events changes nothing.

    @property
    def end_s(self) -> float:
        """Simulated time the run stops at, s (every event before it is processed)."""
        return self.scenario.duration_s + 1e-9

    def start(self, progress: ProgressFn | None = None) -> None:
        """Open the first segment and start the tick process (events scheduled before stay first at t = 0)."""
        self.recorder.start_segment(0.0, 0, self.schedule)
        self._progress = progress
        self._loop_s = 0.0
        self.env.process(self._physics(self.scenario.duration_s, progress))

    def advance(self, until_s: float) -> None:
        """Process every event before ``until_s`` (capped at :attr:`end_s`), simulated s; a time already
        reached does nothing."""
        until_s = min(until_s, self.end_s)
        if until_s <= self.env.now:
            return
        started = time.perf_counter()
        self.env.run(until=until_s)
        self._loop_s += time.perf_counter() - started

    def finish(self) -> RunResult:
        """Close the last segment and return the result; call after ``advance(end_s)``."""
        sc = self.scenario
        self.recorder.end_segment(sc.duration_s, self._detector)
        if self._progress is not None:
            self._progress(sc.duration_s, sc.duration_s)
        return self.recorder.result(
            wall_time_s=self._loop_s, world=self.world, bands=self.bands, switches=self.schedule.switches
        )


__all__ = ["Kernel", "ProgressFn"]
