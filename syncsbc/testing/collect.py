"""Run a schedule to its end and collect the first violation of *every* check, so no check hides another.

``Driver`` (``syncsbc.testing.driver``) stops at the first violation, which is what a hypothesis state
machine wants. The conformance kit wants each check judged on its own: ``CollectingDriver`` records
the first failure of each check and keeps going. A robot whose ``handle()`` or ``view()`` raised is
taken out of the schedule (its later events are not delivered, and it is not replayed), so a crash
reports one ``well-formed`` failure and nothing that follows from the half-updated state. Beyond the
driver's checks it also fails ``isolated`` when a robot changes a message it received (every robot
that hears a broadcast gets the same object), and ``deterministic`` / ``isolated`` at the end on the
replays of every robot, each judged separately.

``run_all(factory, n_robots, n_classes, ops, observers)`` -> {check: Failure}.
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

import numpy as np

from syncsbc.protocols.base import MessageReceived, Protocol

from .driver import Driver, Failure, canonical, class_state

#: Failures after which a schedule cannot go on meaningfully (timer or message storms).
_FATAL_PREFIX = "more than "


class CollectingDriver(Driver):
    """A ``Driver`` that records ``failures[check]`` (the first of each check) and runs on."""

    def __init__(self, factory: Callable[[int], Protocol], n_robots: int, n_classes: int,
                 observers: Sequence[Callable[..., Any]] = ()):
        self.failures: dict[str, Failure] = {}
        self.crashed: set[int] = set()
        super().__init__(factory, n_robots, n_classes, observers=observers)
        if self.failure is not None:  # construction failed: the base driver set it; keep it
            self.failures.setdefault(self.failure.check, self.failure)

    def apply(self, op: Sequence[Any]) -> None:
        """The driver's operations, and two more:

        * ``("echo", k)``: message k (as for deliver) reaches its own sender, as a radio that hears
          its own transmission echoed would deliver it;
        * ``("redeliver", k)``: the k latest messages reach every robot but their sender again,
          newest first (duplicates and reordering of a whole burst, e.g. right after a restart).
        """
        if op[0] == "echo":
            if self.failure is None and self.pool:
                message = self.pool[-1 - int(op[1]) % len(self.pool)]
                self._handle(int(message.sender) % self.n, MessageReceived(message))
        elif op[0] == "redeliver":
            for message in list(reversed(self.pool[-max(1, int(op[1])):])):
                for i in range(self.n):
                    if i != message.sender and self.failure is None:
                        self._handle(i, MessageReceived(message))
        else:
            super().apply(op)

    def _fail(self, check: str, message: str, robot: int) -> None:
        if check not in self.failures:
            self.failures[check] = Failure(check, message, robot, list(self.logs[robot]))
        if message.startswith(_FATAL_PREFIX):
            self.failure = self.failures[check]  # halt the schedule

    def _handle(self, i: int, event: Any) -> None:
        if i in self.crashed or self.failure is not None:
            return
        snapshot = canonical(event.message) if isinstance(event, MessageReceived) else None
        handled = len(self.outputs[i])
        logged = len(self.logs[i])
        super()._handle(i, event)
        if len(self.logs[i]) > logged and len(self.outputs[i]) == handled:
            self.crashed.add(i)  # handle() or view() raised: the base driver reported it
            return
        if snapshot is not None and canonical(event.message) != snapshot:
            self._fail("isolated", f"robot {i} changed a {type(event.message).__name__} it received: "
                       "every robot that hears a broadcast shares that object", i)

    def finish_all(self) -> dict[str, Failure]:
        """The replay checks, each judged on its own; returns every check's first failure."""
        if self.failure is not None or not self.robots:
            return self.failures
        if len(self.robots) > 1 and "isolated" not in self.failures:
            path = shared_object(self.robots[0], self.robots[1])
            if path:
                self._fail("isolated", f"robots 0 and 1 hold the same mutable object at {path}", 0)
        now = class_state(type(self.robots[0]))
        changed = sorted(k for k in set(now) | set(self._class_state) if now.get(k) != self._class_state.get(k))
        if changed:
            self._fail("isolated", f"class attribute {changed[0]} changed while robots ran: state shared between robots", 0)
        for i in range(self.n):
            if i in self.crashed:
                continue
            runs = []
            try:
                for _ in range(2):
                    fresh = self.factory(i)
                    runs.append([canonical((fresh.handle(t, e), fresh.view())) for t, e in self.logs[i]])
            except Exception as exc:  # noqa: BLE001 - report, never crash the kit
                self._fail("deterministic", f"replaying robot {i}'s events raised {exc!r}", i)
                continue
            if runs[0] != runs[1] and "deterministic" not in self.failures:
                k = next(j for j, (x, y) in enumerate(zip(runs[0], runs[1])) if x != y)
                self._fail("deterministic", f"two fresh instances given the same events differ at event {k}", i)
                self.failures["deterministic"].events = self.failures["deterministic"].events[: k + 1]
            elif runs[0] != self.outputs[i] and "isolated" not in self.failures:
                k = next(j for j, (x, y) in enumerate(zip(runs[0], self.outputs[i])) if x != y)
                self._fail("isolated", f"robot {i} alone behaves differently than beside other robots (event {k})", i)
                self.failures["isolated"].events = self.failures["isolated"].events[: k + 1]
        return self.failures


_MUTABLE = (dict, list, set, bytearray, np.ndarray)
_LEAVES = (int, float, str, bytes, bool, complex, type(None), tuple, frozenset, type)


def _reachable(obj: Any, depth: int, path: str, out: dict[int, str]) -> None:
    """Ids of the mutable containers and attribute-holding objects reachable from ``obj`` -> a path."""
    if depth < 0 or isinstance(obj, _LEAVES) or callable(obj) and not hasattr(obj, "__dict__"):
        return
    if isinstance(obj, _MUTABLE) or hasattr(obj, "__dict__"):
        if id(obj) in out:
            return
        out[id(obj)] = path
    if isinstance(obj, dict):
        items = [(f"{path}[{k!r}]", v) for k, v in list(obj.items())[:64]]
    elif isinstance(obj, (list, set)):
        items = [(f"{path}[{i}]", v) for i, v in enumerate(list(obj)[:64])]
    elif hasattr(obj, "__dict__") and not isinstance(obj, type):
        items = [(f"{path}.{k}", v) for k, v in vars(obj).items()]
    else:
        items = []
    for sub, value in items:
        _reachable(value, depth - 1, sub, out)


def shared_object(a: Any, b: Any, depth: int = 3) -> str | None:
    """Where robot ``a`` reaches a mutable object (a dict, list, set, array or object with attributes)
    that robot ``b`` reaches too, within ``depth`` attribute or item steps; None when they share none."""
    seen_a: dict[int, str] = {}
    seen_b: dict[int, str] = {}
    for k, v in vars(a).items():
        _reachable(v, depth, f"self.{k}", seen_a)
    for k, v in vars(b).items():
        _reachable(v, depth, f"self.{k}", seen_b)
    common = [seen_a[i] for i in seen_a if i in seen_b]
    return min(common, key=len) if common else None


def run_all(
    factory: Callable[[int], Protocol],
    n_robots: int,
    n_classes: int,
    ops: Sequence[Sequence[Any]],
    observers: Sequence[Callable[..., Any]] = (),
    replay: bool = True,
) -> dict[str, Failure]:
    """Apply every operation, then (unless ``replay`` is False) the replay checks; {check: first failure}."""
    driver = CollectingDriver(factory, n_robots, n_classes, observers)
    for op in ops:
        if driver.failure is not None:
            break
        driver.apply(op)
    return driver.finish_all() if replay else driver.failures


def first_step(ops: Sequence[Sequence[Any]], factory, n_robots: int, n_classes: int, check: str,
               observers: Sequence[Callable[..., Any]] = ()) -> int | None:
    """Index of the schedule operation after which ``check`` first fails (len(ops) for an end-of-run
    replay check), or None when it does not fail."""
    driver = CollectingDriver(factory, n_robots, n_classes, observers)
    if check in driver.failures:
        return 0
    for k, op in enumerate(ops):
        if driver.failure is not None:
            break
        driver.apply(op)
        if check in driver.failures:
            return k
    driver.finish_all()
    return len(ops) if check in driver.failures else None
