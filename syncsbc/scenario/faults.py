"""Scenario section ``faults``: timed, seeded faults of links (partitions, blackouts, isolation) and robots.

Windows hold on [start_s, start_s + duration_s); ``duration_s: null`` lasts to the end of the run.
Robot indices are 0-based; ``robot: random`` picks one with the seeded stream ``faults.choose``.
``syncsbc.net.faults.FaultTimeline`` turns this section into what the medium and the kernel apply.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import Field, PlainValidator, WithJsonSchema, model_validator

from .base import Section


def _robot_choice(value: Any) -> int | str:
    if value == "random":
        return "random"
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f"expected a robot index (0-based) or 'random', got {value!r}")
    return int(value)


RobotChoice = Annotated[
    Any,
    PlainValidator(_robot_choice),
    WithJsonSchema({"anyOf": [{"type": "integer", "minimum": 0}, {"const": "random"}]}),
]

Direction = Literal["symmetric", "one_way"]
_DIRECTION = (
    "'symmetric': no message crosses between groups; 'one_way': a message is blocked only from a robot in an "
    "earlier-listed group to one in a later group (unlisted robots form the last group)."
)


class Window(Section):
    start_s: float = Field(0.0, ge=0, description="When the fault begins, seconds of simulated time.")
    duration_s: float | None = Field(None, gt=0, description="How long it lasts, seconds; null: to the end.")

    @property
    def end_s(self) -> float:
        """When the fault ends, seconds (inf when it never does)."""
        return math.inf if self.duration_s is None else self.start_s + self.duration_s


class PartitionFault(Window):
    """The swarm split into groups; robots not listed together form one more group."""

    groups: list[list[int]] = Field(min_length=1, description="Disjoint lists of robot indices.")
    direction: Direction = Field("symmetric", description=_DIRECTION)

    @model_validator(mode="after")
    def _disjoint(self) -> "PartitionFault":
        where: dict[int, int] = {}
        for g, members in enumerate(self.groups):
            if not members:
                raise ValueError(f"group {g} is empty")
            for r in members:
                if r in where:
                    raise ValueError(f"robot {r} is in group {where[r]} and in group {g}; groups must be disjoint")
                where[r] = g
        return self


class BlackoutFault(Window):
    """The radios of these robots are off: they neither send nor receive."""

    robots: list[int] = Field(min_length=1, description="Robot indices (0-based).")


class IsolateFault(Window):
    """One robot cut off from all others (a partition of one)."""

    robot: RobotChoice = Field("random", description="Robot index (0-based) or 'random' (seeded).")
    direction: Direction = Field(
        "symmetric", description="'symmetric': it neither hears nor is heard; 'one_way': it is not heard but hears."
    )


class CrashFault(Section):
    """A robot stops (no sensing, control, sending or receiving) and may restart."""

    robot: RobotChoice = Field("random", description="Robot index (0-based) or 'random' (seeded).")
    at_s: float = Field(0.0, ge=0, description="Crash time, seconds of simulated time.")
    restart_after_s: float | None = Field(None, gt=0, description="Down time before restarting, seconds; null: never.")
    keep_state: bool = Field(
        False, description="On restart keep the protocol state (a reboot from flash) or start fresh (a cold boot)."
    )

    @property
    def end_s(self) -> float:
        """Restart time, seconds (inf when it never restarts)."""
        return math.inf if self.restart_after_s is None else self.at_s + self.restart_after_s


#: Clock rates must stay positive: |drift| at most 10% (real oscillators: tens of ppm).
MAX_DRIFT_PPM = 1e5


class ClockSpec(Section):
    """One robot's clock: local time = offset_s + (1 + drift_ppm * 1e-6) * global time."""

    robot: int = Field(ge=0, description="Robot index (0-based).")
    offset_s: float = Field(0.0, description="Local clock reading at global time 0, seconds.")
    drift_ppm: float = Field(
        0.0, ge=-MAX_DRIFT_PPM, le=MAX_DRIFT_PPM, description="Rate error, parts per million (+: runs fast)."
    )


class ClocksConfig(Section):
    offset_std_s: float = Field(0.0, ge=0, description="Std of a seeded Gaussian offset per robot, seconds.")
    drift_std_ppm: float = Field(
        0.0, ge=0, le=MAX_DRIFT_PPM / 10, description="Std of a seeded Gaussian drift per robot, ppm."
    )
    robots: list[ClockSpec] = Field(default_factory=list, description="Explicit clocks; they replace the random ones.")


class FaultsConfig(Section):
    """Every fault of a run. Empty by default: a perfect swarm on the configured network."""

    partitions: list[PartitionFault] = Field(default_factory=list)
    blackouts: list[BlackoutFault] = Field(default_factory=list)
    isolate: list[IsolateFault] = Field(default_factory=list)
    crashes: list[CrashFault] = Field(default_factory=list)
    clocks: ClocksConfig = Field(default_factory=ClocksConfig)


def _window(start: float, end: float) -> str:
    return f"{start:g}-{end:g} s" if math.isfinite(end) else f"{start:g} s on"


def _overlap(a0: float, a1: float, b0: float, b1: float) -> bool:
    return a0 < b1 and b0 < a1


def check_faults(faults: FaultsConfig, n_robots: int) -> None:
    """Raise ValueError (naming the field) for robots that do not exist and for contradicting windows.

    Contradictions: a robot that crashes while already down; two clocks for one robot; a 'random' crash
    with no robot left to pick; a partition whose only group holds every robot (it cuts nothing).
    Overlapping partitions, blackouts and isolations are not contradictions: their cuts add up.
    """

    def exists(robots: list[int], where: str) -> None:
        bad = [r for r in robots if not 0 <= r < n_robots]
        if bad:
            raise ValueError(f"{where}: robot(s) {bad} do not exist (count is {n_robots})")

    for i, part in enumerate(faults.partitions):
        for g, members in enumerate(part.groups):
            exists(members, f"faults.partitions.{i}.groups.{g}")
        if len(part.groups) == 1 and len(part.groups[0]) == n_robots:
            raise ValueError(f"faults.partitions.{i}.groups: one group holds every robot, so nothing is cut")
    for i, blackout in enumerate(faults.blackouts):
        exists(blackout.robots, f"faults.blackouts.{i}.robots")
    for i, iso in enumerate(faults.isolate):
        if iso.robot != "random":
            exists([iso.robot], f"faults.isolate.{i}.robot")
        if n_robots < 2:
            raise ValueError(f"faults.isolate.{i}: isolating needs at least 2 robots")
    for i, crash in enumerate(faults.crashes):
        if crash.robot != "random":
            exists([crash.robot], f"faults.crashes.{i}.robot")
        for j, other in enumerate(faults.crashes[:i]):
            if not _overlap(crash.at_s, crash.end_s, other.at_s, other.end_s):
                continue
            if crash.robot != "random" and crash.robot == other.robot:
                raise ValueError(
                    f"faults.crashes.{i}: robot {crash.robot} is already down {_window(other.at_s, other.end_s)} "
                    f"(faults.crashes.{j}); crash windows of one robot must not overlap"
                )
        if crash.robot == "random":
            busy = sum(
                _overlap(crash.at_s, crash.end_s, o.at_s, o.end_s) for j, o in enumerate(faults.crashes) if j != i
            )
            if busy >= n_robots:
                raise ValueError(f"faults.crashes.{i}.robot: no robot is free to crash 'random'ly in that window")
    seen: dict[int, int] = {}
    for i, clock in enumerate(faults.clocks.robots):
        exists([clock.robot], f"faults.clocks.robots.{i}.robot")
        if clock.robot in seen:
            raise ValueError(
                f"faults.clocks.robots.{i}: robot {clock.robot} already has a clock (faults.clocks.robots.{seen[clock.robot]})"
            )
        seen[clock.robot] = i
