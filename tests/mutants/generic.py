"""Mutants any protocol author can write: nondeterminism, shared state, crashes, undeclared sizes."""

import random
from dataclasses import dataclass
from typing import ClassVar

from syncsbc.protocols import ESB, Averaging, Broadcast, EntropyFusion, SetTimer
from syncsbc.protocols.stack import STEP
from syncsbc.protocols.trigger import StateMessage


class UsesGlobalRng(EntropyFusion):
    """Jitters its step period with the global random module."""

    CATCHES = ("deterministic",)

    def _on_step(self, now):
        actions = super()._on_step(now)
        return [SetTimer(STEP, a.delay_s * (0.9 + 0.2 * random.random())) if isinstance(a, SetTimer) and a.name == STEP else a
                for a in actions]


class SharesStateInClassList(Averaging):
    """Keeps the vectors it heard in a class-level list: every robot reads every robot's list."""

    CATCHES = ("isolated", "deterministic")
    heard_by_all: list = []

    def _receive(self, now, message):
        self.heard_by_all.append(message.sender)
        return super()._receive(now, message)

    def _extra(self):
        extra = super()._extra()
        extra["heard"] = len(self.heard_by_all)
        return extra


class CrashesOnReorder(ESB):
    """Assumes state messages arrive in order and raises when one does not."""

    CATCHES = ("well-formed",)

    def _receive(self, now, message):
        if isinstance(message, StateMessage):
            last = getattr(self, "_last_seq", {})
            if message.seq <= last.get(message.sender, -1):
                raise AssertionError("state message out of order")
            last[message.sender] = message.seq
            self._last_seq = last
        return super()._receive(now, message)

    def _init_components(self, now):
        super()._init_components(now)
        self._last_seq = {}


@dataclass(frozen=True)
class _Ping(StateMessage):
    hops: int = 0
    kind: ClassVar[str] = "ping"

    def size_bytes(self):  # forgets the hops field
        return self.HEADER_BYTES + 4 + 4 * len(self.state) - 100


class DeclaresWrongSize(ESB):
    """Broadcasts a message whose declared size is below the header size."""

    CATCHES = ("sizes",)

    def _on_step(self, now):
        return super()._on_step(now) + [Broadcast(_Ping(sender=self.robot_id, seq=1, state=(0.0,), hops=1))]
