"""Drive a ``Medium`` without the kernel: scripted or periodic broadcasts over given positions.

For tests, benchmarks and trying network settings. :func:`standalone_medium` builds a medium from the
sections on its own SimPy environment (the one builder for a medium outside a simulation: the
harness's ``MediumNetwork`` uses it too); :func:`run_scripted` applies the fault timeline's crash
events with ``set_crashed`` at their times, sends beacons and records what ``deliver`` receives.
The beacons are the script's, not a protocol's (a beacon's ``seq`` is its journal message id), so no
protocol host is involved; to run protocols over the medium use ``syncsbc.testing.Harness`` with a
``MediumNetwork``.

>>> from syncsbc.scenario.network import NetworkConfig
>>> run = run_scripted(NetworkConfig(), positions=[[0, 0], [0.5, 0], [3, 0]], sends=[(0.0, 0)], duration_s=1)
>>> [(r, m.sender) for _, r, m in run.deliveries]
[(1, 0)]
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, ClassVar, Iterable, Sequence

import numpy as np
import simpy

from ..core.rng import RandomStreams
from ..protocols.base import Message
from ..scenario.faults import FaultsConfig
from ..scenario.network import NetworkConfig
from .faults import FaultTimeline
from .journal import MessageJournal
from .medium import Medium
from .occlusion import Segment


@dataclass(frozen=True)
class Beacon(Message):
    """A test message: a sequence number and ``payload_bytes`` of padding."""

    kind: ClassVar[str] = "beacon"
    seq: int = 0
    payload_bytes: int = 8

    def size_bytes(self) -> int:
        return self.HEADER_BYTES + 4 + self.payload_bytes


Positions = Sequence[Sequence[float]] | np.ndarray | Callable[[float], np.ndarray]


@dataclass
class ScriptedRun:
    """What a scripted run produced. ``deliveries``: (time_s, receiver, message) in delivery order;
    ``positions_at(t)``: the (N, 2) positions at time t, metres."""

    env: simpy.Environment
    medium: Medium
    journal: MessageJournal
    timeline: FaultTimeline
    positions_at: Callable[[float], np.ndarray]
    deliveries: list[tuple[float, int, Message]] = field(default_factory=list)
    sent: dict[int, tuple[float, int]] = field(default_factory=dict)  #: msg id -> (time_s, sender)


def _position_fn(positions: Positions) -> Callable[[float], np.ndarray]:
    if callable(positions):
        return lambda t: np.asarray(positions(t), dtype=float).reshape(-1, 2)
    fixed = np.asarray(positions, dtype=float).reshape(-1, 2)
    return lambda t: fixed


@dataclass
class StandaloneMedium:
    """A medium on its own SimPy environment. ``positions_at(t)``: the (N, 2) positions at t, metres."""

    env: simpy.Environment
    medium: Medium
    journal: MessageJournal
    timeline: FaultTimeline
    streams: RandomStreams
    positions_at: Callable[[float], np.ndarray]


def standalone_medium(
    network: NetworkConfig,
    positions: Positions,
    deliver: Callable[[int, Message], None],
    faults: FaultsConfig | None = None,
    seed: int = 0,
    obstacles: Sequence[Segment] | None = None,
    body_radius_m: float = 0.058,
) -> StandaloneMedium:
    """Build a medium from ``network`` and ``faults`` over ``positions`` (an (N, 2) array in metres, or a
    function of time giving one), with streams seeded by ``seed``; it calls ``deliver(receiver, message)``."""
    env = simpy.Environment()
    at = _position_fn(positions)
    n = len(at(0.0))
    streams = RandomStreams(seed)
    timeline = FaultTimeline(faults or FaultsConfig(), n, streams)
    journal = MessageJournal()
    medium = Medium(
        env, network, timeline, streams, n, lambda: at(env.now), deliver, journal,
        obstacles=obstacles, body_radius_m=body_radius_m,
    )
    return StandaloneMedium(env, medium, journal, timeline, streams, at)


def run_scripted(
    network: NetworkConfig,
    positions: Positions,
    sends: Iterable[tuple[float, int]] = (),
    duration_s: float = 10.0,
    faults: FaultsConfig | None = None,
    seed: int = 0,
    periodic_hz: float | None = None,
    payload_bytes: int = 8,
    obstacles: Sequence[Segment] | None = None,
    body_radius_m: float = 0.058,
) -> ScriptedRun:
    """Run broadcasts through a medium for ``duration_s`` seconds and return the run.

    ``positions``: an (N, 2) array in metres, or a function of time giving one. ``sends``: (time_s,
    sender) pairs. ``periodic_hz``: also make every robot broadcast at this rate, starting at a seeded
    random phase (stream ``scripted.phase``), each from its own small SimPy process.
    """
    deliveries: list[tuple[float, int, Message]] = []

    def deliver(receiver: int, message: Message) -> None:
        deliveries.append((env.now, receiver, message))

    built = standalone_medium(network, positions, deliver, faults, seed, obstacles, body_radius_m)
    env, medium, timeline, streams, at = built.env, built.medium, built.timeline, built.streams, built.positions_at
    n = len(at(0.0))
    run = ScriptedRun(env, medium, built.journal, timeline, at, deliveries)
    seq = [0]

    def send(sender: int) -> None:
        if medium.is_crashed(sender):
            return  # a crashed robot runs nothing, so it sends nothing
        mid = medium.broadcast(sender, Beacon(sender=sender, seq=seq[0], payload_bytes=payload_bytes))
        run.sent[mid] = (env.now, sender)
        seq[0] += 1

    def at_time(t: float, action: Callable[[], None]) -> None:
        env.timeout(t - env.now).callbacks.append(lambda _: action())

    for event in timeline.crash_events:
        at_time(event.time_s, lambda e=event: medium.set_crashed(e.robot, e.crashed))
    for t, sender in sorted(sends):
        at_time(float(t), lambda s=int(sender): send(s))
    if periodic_hz:
        period = 1.0 / periodic_hz
        phases = streams.generator("scripted.phase").random(n) * period

        def beacon(robot: int):
            yield env.timeout(float(phases[robot]))
            while True:
                send(robot)
                yield env.timeout(period)

        for robot in range(n):
            env.process(beacon(robot))
    env.run(until=duration_s)
    return run
