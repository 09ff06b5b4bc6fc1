"""Majority vote: every robot votes for its most likely class and adopts the majority it hears.

A robot smooths its predictions (an EWMA with constant ``alpha``), and its vote is the argmax of the
smoothed vector once that reaches ``confidence`` (no vote before). Every ``period_s`` local seconds
it broadcasts its vote with a sequence number; it keeps the latest vote of each neighbour heard less
than ``ttl_s`` ago (a late or duplicated copy never replaces a newer vote). Internal belief b: its
own vote. Synchronized belief s: the class a strict majority of the votes it knows (its own and its
live neighbours') names, once at least ``quorum`` votes are known; s is empty otherwise.

Messages: ``vote`` (header + seq u32 + vote i16 = 10 bytes) every ``period_s``. Timer: ``vote``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from syncsbc.protocols.base import Action, Broadcast, InternalBeliefChanged, Message, Protocol, ProtocolView, SetTimer, SyncBeliefChanged

VOTE = "vote"
NO_VOTE = -1


@dataclass(frozen=True)
class VoteMessage(Message):
    """A robot's vote (a class index, or -1 for none) with its sequence number."""

    seq: int = 0
    vote: int = NO_VOTE
    kind: ClassVar[str] = "vote"

    def size_bytes(self) -> int:
        return self.HEADER_BYTES + 4 + 2


def _one_hot(k: int | None, m: int) -> tuple[bool, ...]:
    return tuple(i == k for i in range(m))


def majority(votes: list[int], n_classes: int, quorum: int) -> int | None:
    """The class named by more than half of ``votes`` (-1 counts as a vote for nothing), or None."""
    if len(votes) < quorum:
        return None
    counts = np.bincount([v for v in votes if v >= 0], minlength=n_classes)
    k = int(np.argmax(counts))
    return k if counts[k] * 2 > len(votes) else None


def s_is_the_majority(proto, now, before, after, event, actions) -> str | None:
    """s names the strict majority of the votes the robot holds (or is empty when there is none)."""
    want = majority(list(after.extra["votes"].values()), proto.n_classes, proto.quorum)
    if tuple(bool(x) for x in after.s) != _one_hot(want, proto.n_classes):
        return f"s {tuple(bool(x) for x in after.s)} but the votes {after.extra['votes']} give {want}"
    return None


def b_is_the_own_vote(proto, now, before, after, event, actions) -> str | None:
    """b is the robot's own vote, and the vote is the argmax of P once P reaches the confidence."""
    P = after.P
    vote = int(np.argmax(P)) if P.max() >= proto.confidence else NO_VOTE
    if after.extra["votes"].get(proto.robot_id) != vote or tuple(bool(x) for x in after.b) != _one_hot(vote, proto.n_classes):
        return f"own vote {after.extra['votes'].get(proto.robot_id)} / b {tuple(after.b)} but P {np.round(P, 3).tolist()} gives {vote}"
    return None


class MajorityVote(Protocol):
    """Majority vote over the live neighbours' latest votes.

    ``period_s``: vote broadcast period, s; ``ttl_s``: a neighbour's vote expires after this, s;
    ``alpha``: EWMA weight of a new prediction, in (0, 1]; ``confidence``: smoothed probability needed
    to vote; ``quorum``: votes (own included) needed before s is set.
    """

    name: ClassVar[str] = "majority"
    SYNCHRONIZES = True
    INVARIANTS = (s_is_the_majority, b_is_the_own_vote)

    def __init__(self, robot_id: int, n_classes: int, period_s: float = 0.5, ttl_s: float = 3.0,
                 alpha: float = 0.3, confidence: float = 0.5, quorum: int = 2):
        super().__init__(robot_id, n_classes)
        if not (period_s > 0 and ttl_s > 0 and 0 < alpha <= 1 and 0 <= confidence <= 1 and quorum >= 1):
            raise ValueError("period_s, ttl_s > 0; alpha in (0, 1]; confidence in [0, 1]; quorum >= 1")
        self.period_s, self.ttl_s, self.alpha = float(period_s), float(ttl_s), float(alpha)
        self.confidence, self.quorum = float(confidence), int(quorum)
        self._boot = -1
        self._reset()

    def _reset(self) -> None:
        self.P = np.zeros(self.n_classes)
        self.vote = NO_VOTE
        self.heard: dict[int, tuple[int, int, float]] = {}  # sender -> (seq, vote, local time heard)
        self.seq = 0
        self.b = _one_hot(None, self.n_classes)
        self.s = _one_hot(None, self.n_classes)

    def _live_votes(self, now: float) -> dict[int, int]:
        votes = {j: v for j, (_, v, t) in self.heard.items() if now - t < self.ttl_s}
        votes[self.robot_id] = self.vote
        return dict(sorted(votes.items()))

    def _update(self, now: float) -> list[Action]:
        self.heard = {j: e for j, e in self.heard.items() if now - e[2] < self.ttl_s}
        actions: list[Action] = []
        b = _one_hot(self.vote if self.vote >= 0 else None, self.n_classes)
        if b != self.b:
            self.b = b
            actions.append(InternalBeliefChanged(b))
        s = _one_hot(majority(list(self._live_votes(now).values()), self.n_classes, self.quorum), self.n_classes)
        if s != self.s:
            self.s = s
            actions.append(SyncBeliefChanged(s))
        return actions

    def on_start(self, now: float) -> list[Action]:
        had = any(self.b) or any(self.s)
        self._boot += 1
        self._reset()
        actions: list[Action] = [SetTimer(VOTE, self.period_s)]
        if had:
            actions += [InternalBeliefChanged(self.b), SyncBeliefChanged(self.s)]
        return actions

    def on_prediction(self, now: float, p: np.ndarray) -> list[Action]:
        self.P = self.P + self.alpha * (np.asarray(p, dtype=float) - self.P)
        self.vote = int(np.argmax(self.P)) if self.P.max() >= self.confidence else NO_VOTE
        return self._update(now)

    def on_message(self, now: float, message: Message) -> list[Action]:
        if not isinstance(message, VoteMessage) or message.sender == self.robot_id:
            return []
        last = self.heard.get(message.sender)
        stale = last is not None and now - last[2] < self.ttl_s and message.seq <= last[0]
        if not stale and -1 <= message.vote < self.n_classes:
            self.heard[message.sender] = (int(message.seq), int(message.vote), now)
        return self._update(now)

    def on_timer(self, now: float, name: str) -> list[Action]:
        if name != VOTE:
            return []
        self.seq += 1
        seq = (self._boot << 24) | self.seq  # a restart's votes outrank the ones before it
        return [SetTimer(VOTE, self.period_s), Broadcast(VoteMessage(self.robot_id, seq, self.vote))] + self._update(now)

    def view(self) -> ProtocolView:
        z = np.zeros(self.n_classes)
        return ProtocolView(P=self.P.copy(), I=z, b=np.array(self.b), s=np.array(self.s),
                            extra={"votes": self._live_votes_view()})

    def _live_votes_view(self) -> dict[int, int]:
        votes = {j: v for j, (_, v, _) in self.heard.items()}
        votes[self.robot_id] = self.vote
        return dict(sorted(votes.items()))
