"""Run N protocol instances without the simulator: no physics, deterministic.

``Harness`` hosts each protocol in a :class:`~syncsbc.host.ProtocolHost` (the simulator's host: same
timers, same action rule) over a network port (:mod:`syncsbc.testing.network`): by default a static or
scripted graph with seeded Bernoulli loss, fixed-plus-exponential delay (so messages reorder) and
duplication on a bare event heap, or the simulator's radio medium (``MediumNetwork``). It adds periodic
predictions and staggered starts. Everything random comes from seeded generators drawn in a fixed
order: same inputs, same ``Trace``.

>>> from syncsbc.protocols import ESB
>>> from syncsbc.testing import Harness, complete, noisy_predictions
>>> h = Harness([ESB(i, 3) for i in range(4)], complete(4), predictions=noisy_predictions(1, 3))
>>> trace = h.run(40.0)
>>> sorted(set(trace.final("s")))
[(False, True, False)]

The same four robots over the radio medium, 0.5 m apart on a line with a 1 m radius:

>>> from syncsbc.scenario.network import NetworkConfig
>>> from syncsbc.testing import MediumNetwork
>>> radio = MediumNetwork(NetworkConfig(radius_m=1.0), [[0.5 * i, 0.0] for i in range(4)], seed=1)
>>> trace = Harness([ESB(i, 3) for i in range(4)], radio, predictions=noisy_predictions(1, 3)).run(40.0)
>>> sorted(set(trace.final("s")))
[(False, True, False)]
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial
from typing import Any, Callable, Sequence

import numpy as np

from syncsbc.host import ProtocolHost, RobotClock, call_at
from syncsbc.measure.sync import SyncMetrics, series_from_changes, sync_metrics
from syncsbc.protocols.base import MessageReceived, PredictionReady, Protocol, ProtocolView

from .network import GraphNetwork

#: (robot, global time s) -> class probabilities, or None for "no prediction now".
PredictionFn = Callable[[int, float], "np.ndarray | None"]


def noisy_predictions(
    true_class: int | Callable[[int, float], int | None],
    n_classes: int,
    *,
    margin: float = 2.5,
    noise: float = 0.5,
    seed: int = 0,
) -> PredictionFn:
    """softmax(margin * onehot(c) + noise * N(0, 1)); ``true_class`` may depend on (robot, t) and be
    None (a uniform-ish guess). Each draw is a pure function of (seed, robot, t)."""

    def predict(robot: int, t: float) -> np.ndarray:
        c = true_class(robot, t) if callable(true_class) else true_class
        rng = np.random.default_rng([seed, robot, int(round(t * 1000))])
        logits = noise * rng.standard_normal(n_classes)
        if c is not None:
            logits[c] += margin
        e = np.exp(logits - logits.max())
        return e / e.sum()

    return predict


@dataclass
class Trace:
    """What a run produced. Times are global seconds; ``b``/``s`` changes are (t, belief) per robot."""

    n_robots: int
    n_classes: int
    until_s: float
    b_changes: list[list[tuple[float, tuple[bool, ...]]]]
    s_changes: list[list[tuple[float, tuple[bool, ...]]]]
    sent: list[tuple[float, int, str, int]] = field(default_factory=list)  #: (t, sender, kind, bytes)
    delivered: int = 0
    dropped: int = 0
    duplicated: int = 0
    events: list[list[tuple[float, Any]]] = field(default_factory=list)  #: per robot (local t, event) if recorded
    views: list[ProtocolView] = field(default_factory=list)  #: final views

    def final(self, which: str = "s") -> list[tuple[bool, ...]]:
        changes = self.b_changes if which == "b" else self.s_changes
        zero = (False,) * self.n_classes
        return [c[-1][1] if c else zero for c in changes]

    def series(self, which: str = "s") -> tuple[np.ndarray, np.ndarray]:
        """(times (T,), beliefs (N, T, M) bool): every robot's belief right after each change time."""
        changes = self.b_changes if which == "b" else self.s_changes
        return series_from_changes(changes, self.n_classes)

    def sync_metrics(self, t_gt: float, true_class: int) -> SyncMetrics:
        """``syncsbc.measure.sync.sync_metrics`` of this run (t_end = until_s), messages included."""
        tb, b = self.series("b")
        ts, s = self.series("s")
        times = np.union1d(tb, ts)
        b = b[:, np.searchsorted(tb, times, side="right") - 1]
        s = s[:, np.searchsorted(ts, times, side="right") - 1]
        return sync_metrics(
            times, b, s, t_gt, true_class, t_end=self.until_s,
            message_times=[t for t, *_ in self.sent], message_kinds=[k for _, _, k, _ in self.sent],
            message_bytes=[n for *_, n in self.sent],
        )

    def messages(self) -> tuple[np.ndarray, list[str]]:
        """(send times, kinds) of every broadcast."""
        return np.array([t for t, *_ in self.sent]), [k for _, _, k, _ in self.sent]


class Harness:
    """Run ``protocols`` (robot i is ``protocols[i]``, whose ``robot_id`` must be i) over ``graph``.

    ``graph`` is a communication graph (``StaticGraph``, ``ScriptedGraph``), run as a ``GraphNetwork``
    with ``loss`` and ``duplicate`` (per-delivery probabilities), ``delay_s`` plus an exponential with
    mean ``jitter_s`` per delivery and ``seed``; or a ready network (``GraphNetwork``, ``MediumNetwork``),
    which then holds those settings itself. ``predictions`` is called every ``prediction_period_s`` per
    robot (phases staggered by robot); ``start_s[i]`` is when robot i boots (it hears nothing before);
    robot i's clock reads ``clock_offset_s[i] + (1 + clock_drift_ppm[i] 1e-6) t`` at global time t.
    A network's crash events crash and restart robots; a restart without state builds the robot anew
    with ``factory(robot_id)``. ``observer(robot, local_t, event, actions, before_view, after_view)``
    is called after every event a robot handled, when given. A protocol's malformed or unknown
    action raises ``syncsbc.host.ProtocolError``.
    """

    def __init__(
        self,
        protocols: Sequence[Protocol],
        graph,
        *,
        predictions: PredictionFn | None = None,
        prediction_period_s: float = 0.5,
        loss: float = 0.0,
        delay_s: float = 0.0,
        jitter_s: float = 0.0,
        duplicate: float = 0.0,
        seed: int = 0,
        start_s: Sequence[float] | None = None,
        clock_offset_s: Sequence[float] | None = None,
        clock_drift_ppm: Sequence[float] | None = None,
        factory: Callable[[int], Protocol] | None = None,
        record_events: bool = False,
        observer: Callable[..., None] | None = None,
    ):
        n = len(protocols)
        if graph.n != n:
            raise ValueError(f"graph has {graph.n} robots, {n} protocols given")
        for i, p in enumerate(protocols):
            if p.robot_id != i:
                raise ValueError(f"protocols[{i}] has robot_id {p.robot_id}")
        if hasattr(graph, "broadcast"):
            if loss or delay_s or jitter_s or duplicate:
                raise ValueError("loss, delay_s, jitter_s and duplicate belong to the network given")
            self.network = graph
        else:
            self.network = GraphNetwork(graph, loss=loss, delay_s=delay_s, jitter_s=jitter_s, duplicate=duplicate,
                                        seed=seed)
        self.graph = graph
        self.predictions = predictions
        self.prediction_period_s = float(prediction_period_s)
        self.start_s = list(start_s) if start_s is not None else [0.0] * n
        offsets = list(clock_offset_s) if clock_offset_s is not None else [0.0] * n
        drifts = list(clock_drift_ppm) if clock_drift_ppm is not None else [0.0] * n
        self.record_events = record_events
        self.observer = observer
        self.scheduler = self.network.scheduler
        self.hosts = [
            ProtocolHost(
                p, scheduler=self.scheduler, broadcast=partial(self.network.broadcast, i),
                clock=RobotClock(offsets[i], drifts[i]), factory=factory,
                on_internal=self._internal, on_sync=self._sync,
                observer=self._observe if (observer is not None or record_events) else None,
            )
            for i, p in enumerate(protocols)
        ]
        self.network.connect(self._deliver)
        m = protocols[0].n_classes if protocols else 0
        self.trace = Trace(n, m, 0.0, [[] for _ in range(n)], [[] for _ in range(n)], events=[[] for _ in range(n)])

    @property
    def protocols(self) -> list[Protocol]:
        """Each robot's current protocol instance."""
        return [h.protocol for h in self.hosts]

    def run(self, until_s: float) -> Trace:
        """Process every event up to and including ``until_s`` global seconds."""
        sched = self.scheduler
        n = len(self.hosts)
        for i in range(n):
            call_at(sched, self.start_s[i], self.hosts[i].boot)
            if self.predictions is not None:
                phase = self.prediction_period_s * (i + 1) / (n + 1)
                call_at(sched, self.start_s[i] + phase, partial(self._predict, i))
        for ev in self.network.crash_events:
            call_at(sched, ev.time_s, partial(self._fault, ev))
        sched.run(until_s)
        net = self.network
        self.trace.sent = list(net.sent)
        self.trace.delivered, self.trace.dropped, self.trace.duplicated = net.delivered, net.dropped, net.duplicated
        self.trace.until_s = until_s
        self.trace.views = [h.protocol.view() for h in self.hosts]
        return self.trace

    # ------------------------------------------------------------------ ports

    def _internal(self, robot: int, t: float, b: tuple) -> None:
        self.trace.b_changes[robot].append((t, tuple(b)))

    def _sync(self, robot: int, t: float, s: tuple) -> None:
        self.trace.s_changes[robot].append((t, tuple(s)))

    def _deliver(self, robot: int, message) -> None:
        self.hosts[robot].handle(MessageReceived(message))

    def _predict(self, robot: int) -> None:
        self.scheduler.call_later(self.prediction_period_s, partial(self._predict, robot))
        p = self.predictions(robot, self.scheduler.now())
        if p is not None:
            self.hosts[robot].handle(PredictionReady(np.asarray(p, dtype=float)))

    def _fault(self, ev) -> None:
        host = self.hosts[ev.robot]
        self.network.set_crashed(ev.robot, ev.crashed)
        if ev.crashed:
            host.crash()
        else:
            host.restart(ev.keep_state)

    def _observe(self, robot: int, local: float, event, actions, before, after) -> None:
        if self.record_events:
            self.trace.events[robot].append((local, event))
        if self.observer is not None:
            self.observer(robot, local, event, actions, before, after)
