"""One robot's protocol instance, hosted behind ports.

A :class:`ProtocolHost` owns what a protocol must not: time, timers, the radio and the logs. It hands
each event to the protocol with the robot's *local* time (its :class:`~syncsbc.core.clock.RobotClock`
reading of the scheduler's global time) and carries out the actions, checked by the one rule of
:mod:`syncsbc.host.actions`:

* ``Broadcast`` -> the ``broadcast(message)`` port;
* ``SetTimer(name, delay)`` -> an entry in the timer table, due ``delay`` local seconds from now. A
  re-set replaces the pending timer of that name (each entry is a token; a firing whose token is no
  longer in the table is dropped), ``CancelTimer`` removes it, a crash or a (re)start empties the
  table, and the protocol hears ``TimerFired(name)`` when it falls due;
* ``InternalBeliefChanged`` / ``SyncBeliefChanged`` -> the ``on_internal`` / ``on_sync`` hooks, called
  as ``hook(robot, t_global, belief)``; ``on_view(robot, t_global, view)`` is called once per event that
  was a prediction or changed a belief (the simulator's beliefs.csv);
* ``observer(robot, local_t, event, actions, before_view, after_view)``, when given, is called after
  every event the protocol handled (the harness's and the kit's watch on invariants).

Lifecycle: events reach the protocol only between ``boot()`` and ``crash()`` (a robot that is not
running hears nothing); ``restart(keep_state)`` comes back with the same instance or a fresh one from
``factory(robot)``, and delivers ``Started``.
"""

from __future__ import annotations

from functools import partial
from typing import Any, Callable

from ..protocols.base import (
    Broadcast,
    CancelTimer,
    InternalBeliefChanged,
    Message,
    MessageReceived,
    PredictionReady,
    Protocol,
    SetTimer,
    Started,
    SyncBeliefChanged,
    TimerFired,
)
from ..errors import ProtocolCrash
from .actions import ProtocolError, belief_problem, delay_problem, message_problem, timer_name_problem
from ..core.clock import IDEAL, RobotClock
from .scheduler import Scheduler

_INF = float("inf")

BeliefHook = Callable[[int, float, tuple], None]
ViewHook = Callable[[int, float, Any], None]
#: A stricter look at a broadcast payload: (check, reason) when it is refused, else None.
MessageCheck = Callable[[Message, int], "tuple[str, str] | None"]
Observer = Callable[[int, float, Any, list, Any, Any], None]


class _Timer:
    """A pending timer: its global due time; the object itself is the token a firing must match."""

    __slots__ = ("due_s",)

    def __init__(self, due_s: float):
        self.due_s = due_s


class ProtocolHost:
    """Host ``protocol`` (robot ``protocol.robot_id``) on ``scheduler`` with ``clock`` and the ports.

    ``broadcast(message)`` sends on the robot's radio; ``factory(robot)`` builds a fresh instance for
    ``restart(keep_state=False)``; the hooks are optional; ``check_message(message, robot)``, when given,
    is a stricter look at each broadcast payload (the conformance kit's size checks) whose
    ``(check, reason)`` raises a ProtocolError. The host starts not booted.
    """

    __slots__ = (
        "protocol", "robot", "n_classes", "scheduler", "clock", "factory", "booted", "down",
        "_broadcast", "_on_internal", "_on_sync", "_on_view", "_observer", "_check_message", "_timers", "_now", "_local", "_delay",
    )

    def __init__(
        self,
        protocol: Protocol,
        *,
        scheduler: Scheduler,
        broadcast: Callable[[Message], Any],
        clock: RobotClock = IDEAL,
        factory: Callable[[int], Protocol] | None = None,
        on_internal: BeliefHook | None = None,
        on_sync: BeliefHook | None = None,
        on_view: ViewHook | None = None,
        observer: Observer | None = None,
        check_message: MessageCheck | None = None,
    ):
        self.protocol = protocol
        self.robot = int(protocol.robot_id)
        self.n_classes = int(protocol.n_classes)
        self.scheduler = scheduler
        self.clock = clock
        self.factory = factory
        self.booted = False  #: Started has been delivered once
        self.down = False  #: crashed and not yet restarted
        self._broadcast = broadcast
        self._on_internal = on_internal
        self._on_sync = on_sync
        self._on_view = on_view
        self._observer = observer
        self._check_message = check_message
        self._timers: dict[str, _Timer] = {}
        self._now = scheduler.now
        self._local = clock.local_time
        self._delay = clock.global_delay

    # ------------------------------------------------------------------ lifecycle

    @property
    def running(self) -> bool:
        """Whether events reach the protocol now."""
        return self.booted and not self.down

    def boot(self) -> list | None:
        """The robot powers on: an empty timer table, then ``Started``."""
        self.booted = True
        self._timers.clear()
        return self.handle(Started())

    def crash(self) -> None:
        """The robot stops: pending timers are dropped and nothing reaches it until ``restart``."""
        self.down = True
        self._timers.clear()

    def restart(self, keep_state: bool = True) -> list | None:
        """Back up after a crash with the same protocol state, or a fresh instance from ``factory``."""
        self.down = False
        if not keep_state:
            if self.factory is None:
                raise ValueError(f"robot {self.robot}: restart without state needs a factory")
            self.protocol = self.factory(self.robot)
        self._timers.clear()
        return self.handle(Started())

    # ------------------------------------------------------------------ events

    def local_now(self) -> float:
        """The robot's local time now, seconds."""
        return self._local(self._now())

    def predict(self, p) -> list | None:
        return self.handle(PredictionReady(p))

    def deliver(self, message: Message) -> list | None:
        return self.handle(MessageReceived(message))

    def due_timers(self) -> dict[str, float]:
        """Pending timers: name -> global due time, seconds."""
        return {name: entry.due_s for name, entry in self._timers.items()}

    def cancel(self, name: str) -> None:
        """Drop the pending timer ``name``, if any (what ``CancelTimer`` does)."""
        self._timers.pop(name, None)

    def fire(self, name: str) -> list | None:
        """Fire the pending timer ``name`` now (for a runner that polls ``due_timers`` itself)."""
        entry = self._timers.get(name)
        if entry is None:
            return None
        return self._fire(name, entry)

    def _fire(self, name: str, entry: _Timer) -> list | None:
        if self._timers.get(name) is not entry:
            return None  # re-set, cancelled, or dropped by a crash or restart
        del self._timers[name]
        return self.handle(TimerFired(name))

    def handle(self, event) -> list | None:
        """Give ``event`` to the protocol now and carry out its actions; None when the robot is not running."""
        if self.down or not self.booted:
            return None
        t = self._now()
        local = self._local(t)
        protocol = self.protocol
        observer = self._observer
        before = protocol.view() if observer is not None else None
        try:
            actions = protocol.handle(local, event)
        except Exception as exc:  # the run ends with one line naming robot, time and event (cli)
            raise ProtocolCrash(self.robot, t, local, event, exc) from exc
        if type(actions) is not list:
            raise ProtocolError(self.robot, local, event, f"handle() returned {type(actions).__name__}, not a list",
                                actions=actions)
        changed = type(event) is PredictionReady
        for a in actions:
            kind = type(a)
            # exact types first (the hot path), subclasses through isinstance
            if kind is SetTimer or (kind is not Broadcast and isinstance(a, SetTimer)):
                name, delay = a.name, a.delay_s
                if type(name) is not str or not name or type(delay) is not float or not 0.0 <= delay < _INF:
                    problem = timer_name_problem(a, name, True) or delay_problem(name, delay)
                    if problem:
                        raise ProtocolError(self.robot, local, event, problem, actions=actions)
                    delay = float(delay)
                d = self._delay(delay)
                entry = _Timer(t + d)
                self._timers[name] = entry
                self.scheduler.call_later(d, partial(self._fire, name, entry))
            elif kind is Broadcast or isinstance(a, Broadcast):
                message = a.message
                if not isinstance(message, Message) or message.sender != self.robot:
                    raise ProtocolError(self.robot, local, event, message_problem(message, self.robot), actions=actions)
                if self._check_message is not None:
                    refused = self._check_message(message, self.robot)
                    if refused:
                        raise ProtocolError(self.robot, local, event, refused[1], check=refused[0], actions=actions)
                self._broadcast(message)
            elif isinstance(a, CancelTimer):
                if type(a.name) is not str and timer_name_problem(a, a.name, False):
                    raise ProtocolError(self.robot, local, event, timer_name_problem(a, a.name, False), actions=actions)
                self._timers.pop(a.name, None)
            elif isinstance(a, InternalBeliefChanged):
                problem = belief_problem(a, a.b, self.n_classes)
                if problem:
                    raise ProtocolError(self.robot, local, event, problem, actions=actions)
                changed = True
                if self._on_internal is not None:
                    self._on_internal(self.robot, t, a.b)
            elif isinstance(a, SyncBeliefChanged):
                problem = belief_problem(a, a.s, self.n_classes)
                if problem:
                    raise ProtocolError(self.robot, local, event, problem, actions=actions)
                changed = True
                if self._on_sync is not None:
                    self._on_sync(self.robot, t, a.s)
            else:
                raise ProtocolError(self.robot, local, event, f"unknown action {a!r}", actions=actions)
        if changed and self._on_view is not None:
            self._on_view(self.robot, t, protocol.view())
        if observer is not None:
            observer(self.robot, local, event, actions, before, protocol.view())
        return actions
