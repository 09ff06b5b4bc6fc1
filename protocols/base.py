"""The interface every protocol implements: one robot's pure state machine.

A protocol is handed events (the robot started, a new smoothed-or-raw prediction, a message heard,
a timer fired) together with the robot's *local* time in seconds, and answers with a list of
actions. It never reads global state, never sleeps, never draws from a global RNG: everything it
knows arrived through these calls. The simulation kernel (or a test harness) interprets the actions.

This module imports only the standard library and numpy, like all of ``syncsbc.protocols``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar, Union

import numpy as np


# --------------------------------------------------------------------------- messages


@dataclass(frozen=True)
class Message:
    """A broadcast payload. Subclasses are frozen dataclasses that declare their wire size.

    ``kind`` names the message type in journals and statistics. ``size_bytes()`` is the size on
    the wire in bytes, header included; every subclass must define it from its fields.
    """

    sender: int
    kind: ClassVar[str] = "message"

    HEADER_BYTES: ClassVar[int] = 4  # sender id (2 bytes) + type tag (1) + flags (1)

    def size_bytes(self) -> int:
        """Size on the wire in bytes. Subclasses add their payload to HEADER_BYTES."""
        return self.HEADER_BYTES


# --------------------------------------------------------------------------- events


@dataclass(frozen=True)
class Started:
    """The robot booted (or restarted after a crash)."""


@dataclass(frozen=True)
class PredictionReady:
    """The classifier produced class probabilities ``p`` (shape (M,), sums to 1)."""

    p: np.ndarray


@dataclass(frozen=True)
class MessageReceived:
    message: Message


@dataclass(frozen=True)
class TimerFired:
    name: str


Event = Union[Started, PredictionReady, MessageReceived, TimerFired]


# --------------------------------------------------------------------------- actions


@dataclass(frozen=True)
class Broadcast:
    """Send ``message`` to whoever the medium decides can hear it."""

    message: Message


@dataclass(frozen=True)
class SetTimer:
    """Fire ``TimerFired(name)`` after ``delay_s`` local seconds; replaces a pending timer of that name."""

    name: str
    delay_s: float


@dataclass(frozen=True)
class CancelTimer:
    name: str


@dataclass(frozen=True)
class InternalBeliefChanged:
    """The internal belief b_i changed; ``b`` is one-hot or all zero, shape (M,), dtype bool."""

    b: tuple[bool, ...]


@dataclass(frozen=True)
class SyncBeliefChanged:
    """The synchronized belief s_i changed; ``s`` is one-hot or all zero, shape (M,), dtype bool."""

    s: tuple[bool, ...]


Action = Union[Broadcast, SetTimer, CancelTimer, InternalBeliefChanged, SyncBeliefChanged]


# --------------------------------------------------------------------------- the protocol


@dataclass
class ProtocolView:
    """What a protocol exposes for logging (beliefs.csv); all arrays have shape (M,).

    P: smoothed prediction, I: held (sampled) state, b: internal belief, s: synchronized belief,
    anomaly: anomaly likelihood in [0, 1].
    """

    P: np.ndarray
    I: np.ndarray
    b: np.ndarray
    s: np.ndarray
    anomaly: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)


class Protocol(ABC):
    """One robot's protocol stack.

    Construct with the robot's id, the number of behavior classes and the protocol's parameters
    (keyword arguments, all with defaults). ``handle`` dispatches an event to the ``on_*`` methods.
    """

    name: ClassVar[str] = "protocol"

    #: Per-event invariants the conformance kit (``syncsbc.testing``) checks besides the generic ones.
    #: Each is called as ``f(protocol, now, before, after, event, actions)`` with the views before and
    #: after the event, and returns ``None`` when it holds or a one-line description of the violation.
    INVARIANTS: ClassVar[tuple[Any, ...]] = ()

    #: Whether the protocol forms a synchronized belief s (Stage 2). The conformance kit checks
    #: agreement on s when True and on the internal belief b when False (Stage-1-only protocols).
    SYNCHRONIZES: ClassVar[bool] = True

    def __init__(self, robot_id: int, n_classes: int, **params: Any):
        self.robot_id = int(robot_id)
        self.n_classes = int(n_classes)

    def handle(self, now: float, event: Event) -> list[Action]:
        """Apply one event at local time ``now`` (seconds) and return the actions it causes."""
        if isinstance(event, PredictionReady):
            return self.on_prediction(now, np.asarray(event.p, dtype=float))
        if isinstance(event, MessageReceived):
            return self.on_message(now, event.message)
        if isinstance(event, TimerFired):
            return self.on_timer(now, event.name)
        if isinstance(event, Started):
            return self.on_start(now)
        raise TypeError(f"unknown event {event!r}")

    def on_start(self, now: float) -> list[Action]:
        return []

    @abstractmethod
    def on_prediction(self, now: float, p: np.ndarray) -> list[Action]: ...

    def on_message(self, now: float, message: Message) -> list[Action]:
        return []

    def on_timer(self, now: float, name: str) -> list[Action]:
        return []

    @abstractmethod
    def view(self) -> ProtocolView: ...
