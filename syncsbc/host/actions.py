"""The one rule for what a protocol may answer: a list of the five actions, each well formed.

Every place a protocol runs (the simulator, the in-memory harness, the conformance driver, later
live mode) carries actions out through :class:`~syncsbc.host.ProtocolHost`, which checks each action
right before carrying it out, in the order returned. Anything else -- ``handle()`` returning no list,
an object that is not one of ``Broadcast``, ``SetTimer``, ``CancelTimer``, ``InternalBeliefChanged``,
``SyncBeliefChanged``, or one of them with malformed fields -- raises :class:`ProtocolError` naming the
robot, its local time and the event being handled. Actions before the bad one have been carried out.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import RunFailure
from ..protocols.base import Message

_NUMBERS = (int, float)
_BOOLS = (bool, np.bool_)


class ProtocolError(RunFailure):
    """A protocol answered an event with something the host cannot carry out (a run failure: exit 1,
    like a protocol that raises, :class:`~syncsbc.errors.ProtocolCrash`).

    ``robot``, ``local_s`` (the robot's local time, seconds), ``event`` and ``reason`` say what and
    where; ``check`` is the conformance check it fails (``well-formed``, or ``sizes`` for an undeclared
    message size); ``actions`` is everything ``handle()`` returned.
    """

    def __init__(self, robot: int, local_s: float, event: Any, reason: str, check: str = "well-formed",
                 actions: Any = None):
        self.robot = robot
        self.actions = actions
        self.local_s = local_s
        self.event = event
        self.reason = reason
        self.check = check
        super().__init__(f"robot {robot} at local t={local_s:.6g} s handling {type(event).__name__}: {reason}")


def timer_name_problem(action: Any, name: Any, need_text: bool) -> str | None:
    """Why a timer action's ``name`` is unusable (a SetTimer needs a non-empty string), or None."""
    if not isinstance(name, str) or (need_text and not name):
        return f"{type(action).__name__} with name {name!r}"
    return None


def delay_problem(name: str, delay: Any) -> str | None:
    """Why a SetTimer delay (local seconds) is unusable: it must be a finite real >= 0."""
    if isinstance(delay, _NUMBERS) and math.isfinite(delay) and delay >= 0:
        return None
    return f"SetTimer {name!r} with delay {delay!r}"


def message_problem(message: Any, robot: int) -> str | None:
    """Why a broadcast payload is unusable: it must be a Message sent in the robot's own name."""
    if not isinstance(message, Message):
        return f"broadcast of a non-Message {type(message).__name__}"
    if message.sender != robot:
        return f"robot {robot} broadcast a message with sender {message.sender}"
    return None


def belief_problem(action: Any, value: Any, m: int) -> str | None:
    """Why a belief (``b`` or ``s``) is unusable: a tuple of ``m`` bools, at most one True."""
    if isinstance(value, tuple) and len(value) == m and all(isinstance(x, _BOOLS) for x in value) \
            and sum(map(bool, value)) <= 1:
        return None
    return f"{type(action).__name__} with {value!r}: not a one-hot-or-zero tuple of {m} bools"
