"""The fault timeline of a run: which faults hold when, resolved from the ``faults`` section.

Link faults (partitions, isolation, radio blackouts) are piecewise constant in time; ``link_state(t)``
gives the state holding at ``t`` and the interval over which it holds, so the medium can cache it.
Robot faults are for the kernel: ``crash_events`` (crash and restart times, state kept or lost) and
each robot's clock (``local_time``, ``global_time``, ``global_delay``).

Random choices ('random' robots, clock offsets and drifts) come from the seeded streams
``faults.choose`` and ``faults.clock`` (per robot), so the medium and the kernel, each building a
timeline from the same section and seed, see the same faults.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..core.clock import RobotClock
from ..core.rng import RandomStreams
from ..scenario.faults import FaultsConfig


@dataclass(frozen=True)
class CrashEvent:
    """At ``time_s`` robot ``robot`` goes down (``crashed``) or comes back (not ``crashed``)."""

    time_s: float
    robot: int
    crashed: bool
    keep_state: bool  #: on restart: keep the protocol state (True) or start fresh (False)


@dataclass(frozen=True)
class Cut:
    """One partition: ``group[r]`` is robot r's group; ``one_way`` blocks only lower -> higher groups."""

    group: tuple[int, ...]
    one_way: bool

    def blocks(self, sender: int, receiver: int) -> bool:
        gs, gr = self.group[sender], self.group[receiver]
        return gs < gr if self.one_way else gs != gr


@dataclass(frozen=True)
class LinkState:
    """Link faults holding on [start_s, end_s): radios that are off, and partitions in force."""

    start_s: float
    end_s: float
    radio_off: frozenset[int]
    cuts: tuple[Cut, ...]

    @property
    def quiet(self) -> bool:
        """No link fault at all."""
        return not self.radio_off and not self.cuts

    def blocked(self, sender: int, receiver: int) -> bool:
        """Whether a partition stops a message from ``sender`` reaching ``receiver``."""
        for cut in self.cuts:
            if cut.blocks(sender, receiver):
                return True
        return False


@dataclass(frozen=True)
class _Window:
    start_s: float
    end_s: float

    def holds(self, t: float) -> bool:
        return self.start_s <= t < self.end_s


class FaultTimeline:
    """Faults of ``n_robots`` robots as configured by ``faults``, random choices drawn from ``streams``."""

    def __init__(self, faults: FaultsConfig, n_robots: int, streams: RandomStreams):
        self.n_robots = n = int(n_robots)
        choose = streams.generator("faults.choose")
        self._cuts: list[tuple[_Window, Cut]] = []
        for part in faults.partitions:
            group = [len(part.groups)] * n
            for g, members in enumerate(part.groups):
                for r in members:
                    group[r] = g
            self._cuts.append((_Window(part.start_s, part.end_s), Cut(tuple(group), part.direction == "one_way")))
        for iso in faults.isolate:
            robot = int(choose.integers(n)) if iso.robot == "random" else iso.robot
            group = [1] * n
            group[robot] = 0
            self._cuts.append((_Window(iso.start_s, iso.end_s), Cut(tuple(group), iso.direction == "one_way")))
        self._off = [(_Window(b.start_s, b.end_s), frozenset(b.robots)) for b in faults.blackouts]
        self.downtimes: list[tuple[int, float, float, bool]] = self._resolve_crashes(faults, choose)
        self.crash_events: list[CrashEvent] = self._events()
        self.offset_s, self.drift_ppm = self._clocks(faults, streams)
        #: Each robot's clock (offset and drift), the one formula for local time.
        self.clocks: list[RobotClock] = [RobotClock(o, d) for o, d in zip(self.offset_s.tolist(), self.drift_ppm.tolist())]
        edges = {w.start_s for w, _ in self._cuts + self._off} | {w.end_s for w, _ in self._cuts + self._off}
        self.boundaries: list[float] = sorted(e for e in edges if math.isfinite(e))
        self._states: dict[int, LinkState] = {}

    # ----------------------------------------------------------------- robots

    def _resolve_crashes(self, faults: FaultsConfig, choose: np.random.Generator) -> list[tuple[int, float, float, bool]]:
        """(robot, down_s, up_s, keep_state) per crash; explicit robots first, then 'random' ones in order."""
        resolved: list[tuple[int, int, float, float, bool]] = []
        for i, c in enumerate(faults.crashes):
            if c.robot != "random":
                resolved.append((i, c.robot, c.at_s, c.end_s, c.keep_state))
        for i, c in enumerate(faults.crashes):
            if c.robot == "random":
                busy = {r for _, r, a, b, _ in resolved if a < c.end_s and c.at_s < b}
                free = [r for r in range(self.n_robots) if r not in busy]
                if not free:
                    raise ValueError(f"faults.crashes.{i}.robot: no robot is free to crash in that window")
                resolved.append((i, free[int(choose.integers(len(free)))], c.at_s, c.end_s, c.keep_state))
        return [(r, a, b, k) for _, r, a, b, k in sorted(resolved)]

    def _events(self) -> list[CrashEvent]:
        events = []
        for robot, down, up, keep in self.downtimes:
            events.append(CrashEvent(down, robot, True, keep))
            if math.isfinite(up):
                events.append(CrashEvent(up, robot, False, keep))
        # At one instant a restart comes before a crash, so back-to-back windows never overlap.
        return sorted(events, key=lambda e: (e.time_s, e.crashed, e.robot))

    def crashed(self, robot: int, t: float) -> bool:
        """Whether ``robot`` is scheduled to be down at time ``t`` (seconds)."""
        return any(r == robot and down <= t < up for r, down, up, _ in self.downtimes)

    def _clocks(self, faults: FaultsConfig, streams: RandomStreams) -> tuple[np.ndarray, np.ndarray]:
        cfg = faults.clocks
        offset = np.zeros(self.n_robots)
        drift = np.zeros(self.n_robots)
        if cfg.offset_std_s > 0 or cfg.drift_std_ppm > 0:
            for r in range(self.n_robots):
                o, d = streams.generator("faults.clock", r).standard_normal(2)
                offset[r], drift[r] = o * cfg.offset_std_s, d * cfg.drift_std_ppm
        for spec in cfg.robots:
            offset[spec.robot], drift[spec.robot] = spec.offset_s, spec.drift_ppm
        return offset, drift

    def local_time(self, robot: int, t_global: float) -> float:
        """The robot's clock reading at global time ``t_global``, seconds."""
        return self.clocks[robot].local_time(t_global)

    def global_time(self, robot: int, t_local: float) -> float:
        """The global time at which the robot's clock reads ``t_local``, seconds."""
        return self.clocks[robot].global_time(t_local)

    def global_delay(self, robot: int, local_delay: float) -> float:
        """Global seconds that pass while the robot's clock advances ``local_delay`` seconds."""
        return self.clocks[robot].global_delay(local_delay)

    # ----------------------------------------------------------------- links

    @cached_property
    def has_link_faults(self) -> bool:
        """Whether any partition, isolation or blackout is configured at all."""
        return bool(self._cuts or self._off)

    def link_state(self, t: float) -> LinkState:
        """The link faults holding at time ``t`` (seconds) and the interval they hold over."""
        k = bisect.bisect_right(self.boundaries, t)
        state = self._states.get(k)
        if state is None:
            start = self.boundaries[k - 1] if k > 0 else -math.inf
            end = self.boundaries[k] if k < len(self.boundaries) else math.inf
            off = frozenset().union(*(robots for w, robots in self._off if w.holds(start)))
            cuts = tuple(cut for w, cut in self._cuts if w.holds(start))
            state = self._states[k] = LinkState(start, end, off, cuts)
        return state

    def radio_off(self, robot: int, t: float) -> bool:
        """Whether ``robot``'s radio is blacked out at ``t``."""
        return robot in self.link_state(t).radio_off

    def cut(self, sender: int, receiver: int, t: float) -> bool:
        """Whether a partition blocks ``sender`` -> ``receiver`` at ``t``."""
        return self.link_state(t).blocked(sender, receiver)
