"""An in-memory network for protocol instances: no simulator, no physics, deterministic.

``Harness`` runs N protocols over a static or scripted graph. It owns time (one event heap), the
timers the protocols set, periodic predictions, and broadcast delivery with seeded Bernoulli loss,
fixed-plus-exponential delay (so messages reorder) and duplication. Everything random comes from
one ``numpy`` generator seeded by ``seed``, drawn in a fixed order: same inputs, same ``Trace``.

>>> from syncsbc.protocols import ESB
>>> from syncsbc.testing import Harness, complete, noisy_predictions
>>> h = Harness([ESB(i, 3) for i in range(4)], complete(4), predictions=noisy_predictions(1, 3))
>>> trace = h.run(40.0)
>>> sorted(set(trace.final("s")))
[(False, True, False)]
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from syncsbc.measure.sync import SyncMetrics, series_from_changes, sync_metrics
from syncsbc.protocols.base import (
    Broadcast,
    CancelTimer,
    InternalBeliefChanged,
    MessageReceived,
    PredictionReady,
    Protocol,
    ProtocolView,
    SetTimer,
    Started,
    SyncBeliefChanged,
    TimerFired,
)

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

    ``predictions`` is called every ``prediction_period_s`` per robot (phases staggered by robot);
    ``loss`` and ``duplicate`` are per-delivery probabilities; a delivery takes ``delay_s`` plus an
    exponential with mean ``jitter_s``; ``start_s[i]`` is when robot i receives Started;
    ``clock_offset_s[i]`` is added to global time to give robot i's local time. ``observer(robot,
    local_t, event, actions, before_view, after_view)`` is called after every event when given.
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
        record_events: bool = False,
        observer: Callable[..., None] | None = None,
    ):
        n = len(protocols)
        if graph.n != n:
            raise ValueError(f"graph has {graph.n} robots, {n} protocols given")
        for i, p in enumerate(protocols):
            if p.robot_id != i:
                raise ValueError(f"protocols[{i}] has robot_id {p.robot_id}")
        if not (0 <= loss <= 1 and 0 <= duplicate <= 1) or delay_s < 0 or jitter_s < 0:
            raise ValueError("loss, duplicate in [0, 1]; delay_s, jitter_s >= 0")
        self.protocols = list(protocols)
        self.graph = graph
        self.predictions = predictions
        self.prediction_period_s = float(prediction_period_s)
        self.loss, self.duplicate = float(loss), float(duplicate)
        self.delay_s, self.jitter_s = float(delay_s), float(jitter_s)
        self.rng = np.random.default_rng(seed)
        self.start_s = list(start_s) if start_s is not None else [0.0] * n
        self.offsets = list(clock_offset_s) if clock_offset_s is not None else [0.0] * n
        self.record_events = record_events
        self.observer = observer
        self._heap: list[tuple[float, int, int, str, Any]] = []
        self._order = 0
        self._timers: list[dict[str, int]] = [{} for _ in range(n)]
        m = protocols[0].n_classes if protocols else 0
        self.trace = Trace(n, m, 0.0, [[] for _ in range(n)], [[] for _ in range(n)], events=[[] for _ in range(n)])

    def _push(self, t: float, robot: int, kind: str, payload: Any) -> None:
        self._order += 1
        heapq.heappush(self._heap, (t, self._order, robot, kind, payload))

    def run(self, until_s: float) -> Trace:
        """Process every event up to and including ``until_s`` global seconds."""
        n = len(self.protocols)
        for i in range(n):
            self._push(self.start_s[i], i, "start", None)
            if self.predictions is not None:
                phase = self.prediction_period_s * (i + 1) / (n + 1)
                self._push(self.start_s[i] + phase, i, "predict", None)
        while self._heap and self._heap[0][0] <= until_s:
            t, _, robot, kind, payload = heapq.heappop(self._heap)
            event = self._event(t, robot, kind, payload)
            if event is not None:
                self._handle(t, robot, event)
        self.trace.until_s = until_s
        self.trace.views = [p.view() for p in self.protocols]
        return self.trace

    def _event(self, t: float, robot: int, kind: str, payload: Any):
        if kind == "start":
            self._timers[robot].clear()
            return Started()
        if kind == "predict":
            self._push(t + self.prediction_period_s, robot, "predict", None)
            p = self.predictions(robot, t)
            return None if p is None else PredictionReady(np.asarray(p, dtype=float))
        if kind == "timer":
            name, token = payload
            if self._timers[robot].get(name) != token:
                return None  # replaced or cancelled
            del self._timers[robot][name]
            return TimerFired(name)
        self.trace.delivered += 1
        return MessageReceived(payload)

    def _handle(self, t: float, robot: int, event) -> None:
        proto = self.protocols[robot]
        local = t + self.offsets[robot]
        before = proto.view() if self.observer is not None else None
        actions = proto.handle(local, event)
        if self.record_events:
            self.trace.events[robot].append((local, event))
        for action in actions:
            if isinstance(action, SetTimer):
                token = self._order + 1
                self._timers[robot][action.name] = token
                self._push(t + action.delay_s, robot, "timer", (action.name, token))
            elif isinstance(action, CancelTimer):
                self._timers[robot].pop(action.name, None)
            elif isinstance(action, Broadcast):
                self._broadcast(t, robot, action.message)
            elif isinstance(action, InternalBeliefChanged):
                self.trace.b_changes[robot].append((t, tuple(action.b)))
            elif isinstance(action, SyncBeliefChanged):
                self.trace.s_changes[robot].append((t, tuple(action.s)))
            else:
                raise TypeError(f"robot {robot} returned an unknown action {action!r}")
        if self.observer is not None:
            self.observer(robot, local, event, actions, before, proto.view())

    def _delay(self) -> float:
        return self.delay_s + (self.rng.exponential(self.jitter_s) if self.jitter_s > 0 else 0.0)

    def _broadcast(self, t: float, sender: int, message) -> None:
        self.trace.sent.append((t, sender, message.kind, message.size_bytes()))
        for j in sorted(self.graph.neighbours(sender, t)):
            if self.loss > 0 and self.rng.random() < self.loss:
                self.trace.dropped += 1
                continue
            self._push(t + self._delay(), j, "deliver", message)
            if self.duplicate > 0 and self.rng.random() < self.duplicate:
                self.trace.duplicated += 1
                self._push(t + self._delay(), j, "deliver", message)
