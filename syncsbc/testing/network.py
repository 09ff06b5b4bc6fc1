"""The harness's network port, two ways: an in-memory graph, or the simulator's radio medium.

A network owns the harness's clock (``scheduler``: ``now``, ``call_later``, ``run(until_s)``), carries
``broadcast(sender, message)`` to receivers through the function given to ``connect`` and counts what
happened (``sent`` as (t, sender, kind, bytes), ``delivered``, ``dropped``, ``duplicated``).

* :class:`GraphNetwork` -- a static or scripted graph with seeded Bernoulli loss, fixed-plus-exponential
  delay (so messages reorder) and duplication, all drawn from one ``numpy`` generator in a fixed order,
  on a bare heap. Cheap and exact: the conformance kit's agreement runs use it.
* :class:`MediumNetwork` -- ``syncsbc.net.medium.Medium`` over given positions and a ``network``
  section: the same latency, loss, capacity, occlusion and fault models as a simulation, journaled,
  on a SimPy environment. ``crash_events`` lists the fault timeline's crashes and restarts for the
  harness to apply to its hosts.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from ..host import HeapScheduler, SimPyScheduler
from ..net.faults import CrashEvent
from ..net.journal import DELIVER, SEND
from ..net.scripted import standalone_medium
from ..protocols.base import Message

Deliver = Callable[[int, Message], None]


class GraphNetwork:
    """Broadcasts reach ``graph.neighbours(sender, t)``; each copy is lost with probability ``loss``,
    takes ``delay_s`` plus an exponential with mean ``jitter_s`` seconds, and is duplicated (a second
    copy with its own delay) with probability ``duplicate``. Draws come from ``default_rng(seed)``."""

    crash_events: Sequence[CrashEvent] = ()

    def __init__(self, graph, *, loss: float = 0.0, delay_s: float = 0.0, jitter_s: float = 0.0,
                 duplicate: float = 0.0, seed: int = 0):
        if not (0 <= loss <= 1 and 0 <= duplicate <= 1) or delay_s < 0 or jitter_s < 0:
            raise ValueError("loss, duplicate in [0, 1]; delay_s, jitter_s >= 0")
        self.graph = graph
        self.n = graph.n
        self.loss, self.duplicate = float(loss), float(duplicate)
        self.delay_s, self.jitter_s = float(delay_s), float(jitter_s)
        self.rng = np.random.default_rng(seed)
        self.scheduler = HeapScheduler()
        self.sent: list[tuple[float, int, str, int]] = []
        self.delivered = self.dropped = self.duplicated = 0
        self._deliver: Deliver | None = None

    def connect(self, deliver: Deliver) -> None:
        self._deliver = deliver

    def _delay(self) -> float:
        return self.delay_s + (self.rng.exponential(self.jitter_s) if self.jitter_s > 0 else 0.0)

    def _arrive(self, receiver: int, message: Message) -> None:
        self.delivered += 1
        self._deliver(receiver, message)

    def broadcast(self, sender: int, message: Message) -> None:
        sched = self.scheduler
        t = sched.now()
        self.sent.append((t, sender, message.kind, message.size_bytes()))
        for j in sorted(self.graph.neighbours(sender, t)):
            if self.loss > 0 and self.rng.random() < self.loss:
                self.dropped += 1
                continue
            sched.call_later(self._delay(), lambda j=j: self._arrive(j, message))
            if self.duplicate > 0 and self.rng.random() < self.duplicate:
                self.duplicated += 1
                sched.call_later(self._delay(), lambda j=j: self._arrive(j, message))


class MediumNetwork:
    """The radio medium of the simulator: ``network`` (a ``NetworkConfig``) over ``positions`` (an
    (N, 2) array in metres, or a function of global time giving one), ``faults`` (a ``FaultsConfig``),
    seeded streams from ``seed``. ``journal`` holds every send, delivery and drop."""

    def __init__(self, network, positions, *, faults=None, seed: int = 0, obstacles=None,
                 body_radius_m: float = 0.058):
        built = standalone_medium(network, positions, self._arrive, faults, seed, obstacles, body_radius_m)
        self.env, self.medium, self.journal, self.timeline = built.env, built.medium, built.journal, built.timeline
        self.n = self.medium.n_robots
        self.scheduler = SimPyScheduler(self.env)
        self.crash_events: Sequence[CrashEvent] = self.timeline.crash_events
        self._deliver: Deliver | None = None

    def connect(self, deliver: Deliver) -> None:
        self._deliver = deliver

    def _arrive(self, receiver: int, message: Message) -> None:
        self._deliver(receiver, message)

    def broadcast(self, sender: int, message: Message) -> None:
        self.medium.broadcast(sender, message)

    def set_crashed(self, robot: int, crashed: bool) -> None:
        self.medium.set_crashed(robot, crashed)

    @property
    def sent(self) -> list[tuple[float, int, str, int]]:
        return self.journal.messages

    def _count(self, want) -> int:
        return sum(len(e[3]) for e in self.journal.entries if e[1] != SEND and want(e))

    @property
    def delivered(self) -> int:
        return self._count(lambda e: e[1] == DELIVER)

    @property
    def dropped(self) -> int:
        return self._count(lambda e: e[1] != DELIVER)

    @property
    def duplicated(self) -> int:
        return self._count(lambda e: e[4])
