"""Drive protocol instances through a schedule and collect the first violated check.

A schedule is a list of operations on ``n_robots`` instances of one protocol (all receive Started
at t = 0 first):

* ``("tick", dt)``: advance global time by dt seconds, firing every timer that falls due, in order;
* ``("predict", robot, p)``: a classifier output for ``robot``;
* ``("deliver", k, robot)``: deliver a message broadcast earlier (k = 0 the latest, 1 the one
  before, ... modulo the number sent) to ``robot`` (the next robot if it is the sender). Any
  message can be delivered any number of times, in any order, or never: losses, duplicates and
  reorderings;
* ``("restart", robot)``: the robot receives Started again;
* ``("run", p, seconds)``: a calm spell: every robot receives prediction p every 0.5 s, timers fire,
  and every message sent meanwhile reaches every other robot at once, in order (this is how a
  short schedule reaches deep states: beliefs formed, epochs rolled, conclusions drawn).

Checks after every event: actions well formed, message kinds and sizes declared, beliefs one-hot or
zero and equal to what the view shows, the view well formed, and the protocol class's INVARIANTS.
At the end (``finish``), each robot's event list is replayed into two fresh instances: they must
agree with each other (deterministic given its inputs) and with the interleaved run (no state
shared between robots).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from syncsbc.errors import ProtocolCrash
from syncsbc.host import ProtocolError, ProtocolHost
from syncsbc.protocols.base import (
    InternalBeliefChanged,
    Message,
    MessageReceived,
    PredictionReady,
    Protocol,
    ProtocolView,
    Started,
    SyncBeliefChanged,
    TimerFired,
)

MAX_FIRINGS_PER_TICK = 10_000
RUN_PREDICTION_S = 0.5  #: prediction period during a "run" operation, seconds
RUN_TICK_S = 0.1  #: deliveries during a "run" happen at this granularity, seconds
MAX_DELIVERIES_PER_INSTANT = 5_000

#: Names of the generic checks, in the order ``syncsbc check`` reports them.
GENERIC_CHECKS = ("deterministic", "isolated", "well-formed", "sizes", "invariants")


@dataclass
class Failure:
    """A violated check: which, why, and the robot's events up to the one that broke it."""

    check: str
    message: str
    robot: int
    events: list[tuple[float, Any]] = field(default_factory=list)


_FIELDS: dict[type, tuple[str, ...]] = {}
_ATOMS = (int, bool, str, type(None))


def canonical(value: Any) -> Any:
    """A comparable, hashable rendering of actions, messages and views (arrays, dataclasses, floats)."""
    t = type(value)
    if t in _ATOMS:
        return value
    if t is float:
        return value if value == value else ("nan",)
    if t is tuple or t is list:
        return tuple(map(canonical, value))
    if isinstance(value, type):  # a class held as a value (a dataclass type is not an instance)
        return ("type", value.__module__, value.__qualname__)
    if t is np.ndarray:
        return ("array", value.dtype.str, value.shape, value.tobytes())
    if t is dict:
        return ("dict", tuple(sorted((str(k), canonical(v)) for k, v in value.items())))
    if t is set or t is frozenset:
        return ("set", tuple(sorted(map(canonical, value), key=repr)))
    names = _FIELDS.get(t)
    if names is None:
        names = tuple(f.name for f in dataclasses.fields(value)) if dataclasses.is_dataclass(value) else ()
        _FIELDS[t] = names
    if names:
        return (t.__qualname__, tuple(canonical(getattr(value, n)) for n in names))
    if isinstance(value, np.generic):
        return canonical(value.item())
    return value


def class_state(cls: type) -> dict[str, Any]:
    """Canonical values of the plain (non-callable, non-descriptor) attributes of ``cls`` and its bases."""
    out: dict[str, Any] = {}
    for klass in cls.__mro__:
        if klass is object:
            continue
        for name, value in vars(klass).items():
            if name.startswith("__") or callable(value) or isinstance(value, (property, staticmethod, classmethod)):
                continue
            out[f"{klass.__qualname__}.{name}"] = canonical(value)
    return out


def check_message(message: Any, sender: int) -> tuple[str, str] | None:
    """(check, reason) when a broadcast message is ill formed or its size undeclared."""
    if not isinstance(message, Message):
        return "well-formed", f"broadcast of a non-Message {type(message).__name__}"
    if message.sender != sender:
        return "well-formed", f"robot {sender} broadcast a message with sender {message.sender}"
    params = getattr(type(message), "__dataclass_params__", None)
    if params is None or not params.frozen:
        return "well-formed", f"{type(message).__name__} is not a frozen dataclass"
    if not isinstance(message.kind, str) or not message.kind or message.kind == Message.kind:
        return "sizes", f"{type(message).__name__} does not name its kind"
    own_fields = [f.name for f in dataclasses.fields(message) if f.name != "sender"]
    if own_fields and type(message).size_bytes is Message.size_bytes:
        return "sizes", f"{type(message).__name__} has fields {own_fields} but does not declare size_bytes()"
    size = message.size_bytes()
    if not isinstance(size, (int, np.integer)) or isinstance(size, bool) or size < Message.HEADER_BYTES:
        return "sizes", f"{type(message).__name__}.size_bytes() returned {size!r}"
    return None


def check_view(view: Any, m: int, b: tuple, s: tuple) -> str | None:
    """Reason the view is ill formed or disagrees with the reported beliefs."""
    if not isinstance(view, ProtocolView):
        return f"view() returned {type(view).__name__}, not ProtocolView"
    for name in ("P", "I", "b", "s"):
        arr = getattr(view, name)
        if not isinstance(arr, np.ndarray) or arr.shape != (m,):
            return f"view().{name} is not an array of shape ({m},)"
    if not (np.all(np.isfinite(view.P)) and np.all(np.isfinite(view.I))):
        return "view() P or I is not finite"
    if isinstance(view.anomaly, bool) or not isinstance(view.anomaly, (float, int, np.floating, np.integer)) \
            or not 0.0 <= float(view.anomaly) <= 1.0:
        return f"view().anomaly {view.anomaly!r} is not in [0, 1]"
    if tuple(bool(x) for x in view.b) != b:
        return f"view().b {tuple(view.b)} differs from the last reported internal belief {b}"
    if tuple(bool(x) for x in view.s) != s:
        return f"view().s {tuple(view.s)} differs from the last reported synchronized belief {s}"
    return None


class _DriverTime:
    """The hosts' scheduler port under the driver: global time is the driver's ``t``. Deferred calls are
    not queued: the driver fires due timers itself from the hosts' tables, in (due, robot, name) order."""

    def __init__(self, driver: "Driver"):
        self._driver = driver

    def now(self) -> float:
        return self._driver.t

    def call_later(self, delay_s: float, fn: Callable[[], None]) -> None:
        return None


class Driver:
    """Run a schedule incrementally (``apply``), then ``finish``; ``failure`` holds the first violation.

    Each robot runs in a ``syncsbc.host.ProtocolHost`` (the simulator's host), so actions are checked by
    the host's one rule; the driver adds the message-size checks on top (``check_message``).
    """

    def __init__(self, factory: Callable[[int], Protocol], n_robots: int, n_classes: int, observers: Sequence[Callable[..., Any]] = ()):
        self.factory = factory
        #: ``observer(i, robot, now, before, after, event, actions)`` -> (check, reason) or None, called
        #: after every event the robot handled without raising (the kit's specification monitors).
        self.observers = tuple(observers)
        self.n = int(n_robots)
        self.m = int(n_classes)
        self.t = 0.0
        self.failure: Failure | None = None
        self.robots: list[Protocol] = []
        self.logs: list[list[tuple[float, Any]]] = [[] for _ in range(self.n)]
        self.outputs: list[list[Any]] = [[] for _ in range(self.n)]
        self.beliefs: list[tuple[tuple, tuple]] = []
        self.pool: list[Message] = []
        zero = (False,) * self.m
        for i in range(self.n):
            try:
                robot = factory(i)
            except Exception as exc:  # noqa: BLE001 - report, never crash the kit
                self.failure = Failure("well-formed", f"constructing robot {i} raised {exc!r}", i)
                return
            if robot.robot_id != i or robot.n_classes != self.m:
                self.failure = Failure("well-formed", f"robot {i} reports robot_id {robot.robot_id}, n_classes {robot.n_classes}", i)
                return
            self.robots.append(robot)
            self.beliefs.append((zero, zero))
            if i == 0:
                self._class_state = class_state(type(robot))
        time = _DriverTime(self)
        #: one host per robot: timers, action checks; broadcasts go to the pool
        self.hosts = [ProtocolHost(robot, scheduler=time, broadcast=self.pool.append, check_message=check_message)
                      for robot in self.robots]
        for i in range(self.n):
            self._handle(i, Started())

    # ----------------------------------------------------------------- operations

    def apply(self, op: Sequence[Any]) -> None:
        if self.failure is not None:
            return
        kind = op[0]
        if kind == "tick":
            self._tick(float(op[1]))
        elif kind == "predict":
            self._handle(int(op[1]) % self.n, PredictionReady(np.asarray(op[2], dtype=float)))
        elif kind == "deliver":
            if self.pool:
                message = self.pool[-1 - int(op[1]) % len(self.pool)]
                robot = int(op[2]) % self.n
                if robot == message.sender:
                    robot = (robot + 1) % self.n
                if robot != message.sender:
                    self._handle(robot, MessageReceived(message))
        elif kind == "restart":
            self._handle(int(op[1]) % self.n, Started())
        elif kind == "run":
            self._run(np.asarray(op[1], dtype=float), float(op[2]))
        else:
            raise ValueError(f"unknown schedule operation {op!r}")

    def _tick(self, dt: float) -> None:
        target = self.t + max(0.0, dt)
        for _ in range(MAX_FIRINGS_PER_TICK):
            due = [(when, i, name) for i, h in enumerate(self.hosts) for name, when in h.due_timers().items()
                   if when <= target]
            if not due or self.failure is not None:
                break
            when, i, name = min(due)
            self.hosts[i].cancel(name)  # it fires now
            self.t = max(self.t, when)
            self._handle(i, TimerFired(name))
        else:
            self.failure = Failure("well-formed", f"more than {MAX_FIRINGS_PER_TICK} timer firings within {dt} s", 0)
        self.t = max(self.t, target)

    def _run(self, p: np.ndarray, seconds: float) -> None:
        end = self.t + max(0.0, seconds)
        sent = len(self.pool)
        next_prediction = self.t
        while self.t < end and self.failure is None:
            if next_prediction <= self.t:
                for i in range(self.n):
                    self._handle(i, PredictionReady(p.copy()))
                next_prediction = self.t + RUN_PREDICTION_S
            self._tick(min(end, self.t + RUN_TICK_S) - self.t)
            burst = 0
            while sent < len(self.pool) and self.failure is None:
                burst += 1
                if burst > MAX_DELIVERIES_PER_INSTANT:
                    self._fail("well-formed", f"more than {MAX_DELIVERIES_PER_INSTANT} messages at one instant: "
                               "messages answered by messages without end", self.pool[sent].sender)
                    return
                message = self.pool[sent]
                sent += 1
                for i in range(self.n):
                    if i != message.sender:
                        self._handle(i, MessageReceived(message))

    # ----------------------------------------------------------------- one event

    def _fail(self, check: str, message: str, robot: int) -> None:
        self.failure = Failure(check, message, robot, list(self.logs[robot]))

    def _handle(self, i: int, event: Any) -> None:
        if self.failure is not None:
            return
        robot = self.robots[i]
        host = self.hosts[i]
        self.logs[i].append((self.t, event))
        refused = None
        try:
            before = robot.view()
            try:
                if isinstance(event, Started):  # a (re)start keeps the state: the driver's robots never crash
                    actions = host.restart(keep_state=True) if host.booted else host.boot()
                else:
                    actions = host.handle(event)
            except ProtocolError as err:
                refused, actions = err, err.actions
            after = robot.view()
        except Exception as exc:  # noqa: BLE001
            cause = exc.error if isinstance(exc, ProtocolCrash) else exc  # the host names robot and time
            self._fail("well-formed", f"handling {type(event).__name__} raised {cause!r}", i)
            return
        self.outputs[i].append(canonical((actions, after)))
        if refused is None:
            for observer in self.observers:  # every handled event, whatever the checks below find
                problem = observer(i, robot, self.t, before, after, event, actions)
                if problem:
                    self._fail(*problem, i)
                    break
        if refused is not None:
            self._fail(refused.check, refused.reason, i)
            return
        b, s = self.beliefs[i]
        for action in actions:
            if isinstance(action, InternalBeliefChanged):
                b = tuple(bool(x) for x in action.b)
            elif isinstance(action, SyncBeliefChanged):
                s = tuple(bool(x) for x in action.s)
        self.beliefs[i] = (b, s)
        problem = check_view(after, self.m, b, s)
        if problem:
            self._fail("well-formed", problem, i)
            return
        for inv in getattr(type(robot), "INVARIANTS", ()):
            try:
                reason = inv(robot, self.t, before, after, event, actions)
            except Exception as exc:  # noqa: BLE001
                reason = f"raised {exc!r}"
            if reason:
                self._fail("invariants", f"{getattr(inv, '__name__', inv)}: {reason}", i)
                return

    # ----------------------------------------------------------------- replay checks

    def finish(self) -> Failure | None:
        """Replay every robot's events into fresh instances; returns the first failure, if any."""
        if self.failure is not None:
            return self.failure
        now = class_state(type(self.robots[0]))
        changed = sorted(k for k in set(now) | set(self._class_state) if now.get(k) != self._class_state.get(k))
        if changed:
            self._fail("isolated", f"class attribute {changed[0]} changed while robots ran: state shared between robots", 0)
            return self.failure
        for i in range(self.n):
            runs = []
            for _ in range(2):
                try:
                    fresh = self.factory(i)
                    runs.append([canonical((fresh.handle(t, e), fresh.view())) for t, e in self.logs[i]])
                except Exception as exc:  # noqa: BLE001
                    self._fail("deterministic", f"replaying robot {i}'s events raised {exc!r}", i)
                    return self.failure
            if runs[0] != runs[1]:
                k = next(j for j, (x, y) in enumerate(zip(runs[0], runs[1])) if x != y)
                self._fail("deterministic", f"two fresh instances given the same events differ at event {k}", i)
                self.failure.events = self.failure.events[: k + 1]
                return self.failure
            if runs[0] != self.outputs[i]:
                k = next(j for j, (x, y) in enumerate(zip(runs[0], self.outputs[i])) if x != y)
                self._fail("isolated", f"robot {i} alone behaves differently than beside other robots (event {k})", i)
                self.failure.events = self.failure.events[: k + 1]
                return self.failure
        return None


def run_schedule(
    factory: Callable[[int], Protocol], n_robots: int, n_classes: int, ops: Sequence[Sequence[Any]], replay: bool = True
) -> Failure | None:
    """Apply every operation, then (unless ``replay`` is False) the replay checks; the first failure or None."""
    driver = Driver(factory, n_robots, n_classes)
    for op in ops:
        driver.apply(op)
        if driver.failure is not None:
            return driver.failure
    return driver.finish() if replay else None
