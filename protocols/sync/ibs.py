"""Integrated Belief Synchronizer: per-class lanes of (epoch, token owner, members), merged as a lattice.

Lane k holds a Lamport epoch e_k, a token owner tau_k (a robot id, or FREE) and a membership set M_k
of the robots whose internal belief is class k. Two copies of a lane merge to the one with the
greater (epoch, owner) - FREE ranks below every id - and to the union of members when those are
equal; the merge is commutative, associative and idempotent, and never below either input.

A robot edits a lane only through its token, and only its own membership:

1. *claim*: if it must join or leave M_k and tau_k is FREE (or held by someone whose claim has sat
   unchanged for ``lease_s``), it sets (e_k + 1, self, M_k) and broadcasts it;
2. *commit*: once the claim is ``settle_s`` old and every live neighbour has echoed it, it sets
   (e_k + 1, FREE, M_k +/- self) - the edit and the release in one step.

A concurrent claim with a greater (epoch, owner) wins the merge: the other robot yields (it is no
longer the owner) and never commits its edit. The echo requirement means two neighbours can never
both commit concurrent claims; robots out of each other's range can, and the union keeps both
additions (a removal lost that way is retried, because the robot sees itself still listed).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Iterable

from ..base import Message
from ..params import check, param
from .gossip import memo
from ..wire import EPOCH_BYTES, F32_BYTES, ID_BYTES, SEQ_BYTES

FREE = -1  #: owner value of a free token (sent as 0; robot ids are sent as id + 1)
COUNT_BYTES = 2  #: member count per lane, u16


@dataclass(frozen=True)
class IbsParams:
    """The Integrated Belief Synchronizer and ESI's conclusion rule."""

    quiet_s: float = param(2.0, "ESI: merged view unchanged this long (authors: 2) ...", "s", ge=0)
    stable_s: float = param(1.0, "... then its local result stable this long (authors: 1).", "s", ge=0)
    settle_s: float = param(0.5, "A claim commits no sooner than this after it was made.", "s", ge=0)
    lease_s: float = param(2.0, "A token held unchanged this long may be taken over.", "s", ge=0)
    forward_s: float = param(0.25, "News merged from a neighbour is forwarded after this (coalesced).", "s", ge=0)
    check_s: float = param(0.4, "Conclusion check period (authors: 0.4).", "s", gt=0)
    min_neighbours: int = param(1, "Live neighbours needed to conclude.", "robots", ge=0)

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True, order=False, slots=True)
class Lane:
    """One class's shared state. Immutable, with slots: receivers of one broadcast share its decoded
    lanes (``from_wire``), and the conformance kit counts only objects with a ``__dict__`` as state."""

    epoch: int = 0
    owner: int = FREE
    members: frozenset[int] = frozenset()

    @property
    def key(self) -> tuple[int, int]:
        return (self.epoch, self.owner)

    def wire(self) -> tuple[int, int, tuple[int, ...]]:
        return (self.epoch, self.owner, tuple(sorted(self.members)))

    @classmethod
    def from_wire(cls, value: Iterable) -> "Lane":
        """The lane a wire tuple encodes. Every receiver of a broadcast decodes the same lanes, and a
        lane is immutable, so ``Lane`` itself hands out one shared instance per recent wire value."""
        if cls is Lane:
            return memo(_FROM_WIRE, value, _decode, _FROM_WIRE_MAX)
        return _decode(value, cls)


def _key_differs(a: Lane, b: Lane) -> bool:
    """a.key != b.key, without building the tuples."""
    ae, be, ao, bo = a.epoch, b.epoch, a.owner, b.owner
    return not ((ae is be or ae == be) and (ao is bo or ao == bo))


_FROM_WIRE: dict = {}
_FROM_WIRE_MAX = 4096  #: decoded lanes remembered (emptied when full)


def _decode(value: Iterable, cls: type = Lane) -> Lane:
    epoch, owner, members = value
    return cls(int(epoch), int(owner), frozenset(int(m) for m in members))


def merge_lane(a: Lane, b: Lane) -> Lane:
    """The greater of ``a`` and ``b`` by (epoch, owner); members united when those are equal.

    The comparison is that of the tuples ``a.key`` and ``b.key`` (elements equal when identical or
    ==), spelt out without building them."""
    ae, be = a.epoch, b.epoch
    if not (ae is be or ae == be):
        if ae > be:
            return a
        if be > ae:
            return b
    else:
        ao, bo = a.owner, b.owner
        if not (ao is bo or ao == bo):
            if ao > bo:
                return a
            if bo > ao:
                return b
    if a.members >= b.members:
        return a
    return Lane(a.epoch, a.owner, a.members | b.members)


def merge_lanes(a: tuple[Lane, ...], b: tuple[Lane, ...]) -> tuple[Lane, ...]:
    """Lane-wise merge."""
    return tuple(merge_lane(x, y) for x, y in zip(a, b, strict=True))


def lane_leq(a: Lane, b: Lane) -> bool:
    """a <= b in the lattice: merging a into b leaves b unchanged."""
    return merge_lane(a, b) == b


@dataclass(frozen=True)
class IbsMessage(Message):
    """The held state I_j with every lane piggybacked.

    Size: header + seq (u32) + M float32 + per lane (epoch u32 + owner u16 + count u16 + 2 bytes per member).
    """

    seq: int = 0
    state: tuple[float, ...] = ()
    lanes: tuple[tuple[int, int, tuple[int, ...]], ...] = ()
    kind: ClassVar[str] = "ibs"

    def size_bytes(self) -> int:
        lanes = self.lanes
        members = sum([len(lane[2]) for lane in lanes])
        fixed = self.HEADER_BYTES + SEQ_BYTES + F32_BYTES * len(self.state)
        return fixed + (EPOCH_BYTES + ID_BYTES + COUNT_BYTES) * len(lanes) + ID_BYTES * members


class Ibs:
    """One robot's lanes, claims and timers. Times are local seconds.

    ``changed_s`` is when the merged view (any lane) last changed; ``dirty`` says the view holds
    something worth broadcasting at the next step (an own claim or commit, news merged in, a
    neighbour seen behind). ``commits`` lists the (lane, claim epoch) committed by the last ``step``.
    """

    def __init__(self, robot_id: int, n_classes: int, settle_s: float = 0.5, lease_s: float = 2.0, now: float = 0.0):
        self.me = int(robot_id)
        self.n_classes = int(n_classes)
        self.settle_s = float(settle_s)
        self.lease_s = float(lease_s)
        self.lanes: list[Lane] = [Lane() for _ in range(self.n_classes)]
        self.claims: dict[int, float] = {}
        self.acks: dict[int, set[int]] = {}
        self.key_since = [float(now)] * self.n_classes
        self.changed_s = float(now)
        self.dirty = False
        self.commits: list[tuple[int, int]] = []
        self._echoed: dict[tuple[int, int], tuple[tuple[int, int], float]] = {}

    # ----------------------------------------------------------------- receiving

    def merge(self, now: float, sender: int, lanes: Iterable[Lane]) -> bool:
        """Merge a neighbour's lanes; returns True when it should hear our view at once: it holds a
        claim we now echo, or a claim concurrent with and below one of ours (so it yields before it
        could commit). A claim is answered at most once per ``settle_s`` (echoes carry claims too)."""
        reply = False
        changed = False
        for k, theirs in enumerate(lanes):
            mine = self.lanes[k]
            # merge_lane returns ``mine`` itself when it is not below ``theirs``, so identity tells
            # whether the lane changed; decoded lanes are shared, so ``theirs is mine`` is common
            if theirs is mine:
                new, same_key = mine, True
            else:
                new = merge_lane(mine, theirs)
                if new is not mine:
                    self.lanes[k] = new
                    changed = True
                    if _key_differs(new, mine):
                        self.key_since[k] = now
                same_key = new is theirs or not _key_differs(new, theirs)
                if new is not theirs:
                    if same_key and type(new) is type(theirs) and new.members == theirs.members:
                        self.lanes[k] = theirs  # equal: keep the shared decoded copy (identity next time)
                    else:
                        self.dirty = True  # the sender is behind: tell it
            if k in self.claims and new.owner == self.me and same_key:
                self.acks[k].add(sender)
            if theirs.owner == sender and theirs.owner != self.me:
                last = self._echoed.get((sender, k))
                if last is None or last[0] != theirs.key or now - last[1] >= self.settle_s:
                    self._echoed[(sender, k)] = (theirs.key, now)
                    reply = True  # echo its claim (once per settle period), or contest it with ours
        if changed:
            self.changed_s = now
            self.dirty = True
        return reply

    # ----------------------------------------------------------------- editing

    def step(self, now: float, desired: int | None, live: Iterable[int]) -> bool:
        """Commit settled claims, then claim the lanes whose membership must change; True if the view changed.

        ``desired`` is the class of the own internal belief (None when it is empty); ``live`` are the
        ids of the live neighbours, all of whom must have echoed a claim before it commits.
        """
        live = set(live)
        self.commits = []
        changed = False
        for k in range(self.n_classes):
            lane = self.lanes[k]
            want = k == desired
            has = self.me in lane.members
            if lane.owner == self.me:
                since = self.claims.setdefault(k, now)  # a claim from before a restart is ours too
                acks = self.acks.setdefault(k, set())
                if now - since >= self.settle_s and live <= acks:
                    members = lane.members | {self.me} if want else lane.members - {self.me}
                    self.lanes[k] = Lane(lane.epoch + 1, FREE, frozenset(members))
                    self.commits.append((k, lane.epoch))
                    del self.claims[k], self.acks[k]
                    self.key_since[k] = now
                    changed = True
                else:
                    self.dirty = True  # keep asking for echoes
                continue
            self.claims.pop(k, None)  # outbid: yield, never commit
            self.acks.pop(k, None)
            held = lane.owner != FREE
            expired = held and now - self.key_since[k] >= self.lease_s
            if (want != has and not held) or expired:
                self.lanes[k] = Lane(lane.epoch + 1, self.me, lane.members)
                self.claims[k] = now
                self.acks[k] = set()
                self.key_since[k] = now
                changed = True
        if changed:
            self.changed_s = now
            self.dirty = True
        return changed

    # ----------------------------------------------------------------- reading

    def result(self, live: Iterable[int]) -> int | None:
        """The one lane listing this robot and every live neighbour, or None."""
        group = set(live) | {self.me}
        fits = [k for k, lane in enumerate(self.lanes) if group <= lane.members]
        return fits[0] if len(fits) == 1 else None

    def tokens_free(self) -> bool:
        return all(lane.owner == FREE for lane in self.lanes)

    def largest(self) -> int | None:
        """The lane with the most members (lowest index on ties), None when all are empty."""
        sizes = [len(lane.members) for lane in self.lanes]
        best = max(sizes)
        return sizes.index(best) if best > 0 else None

    def wire(self) -> tuple[tuple[int, int, tuple[int, ...]], ...]:
        return tuple(lane.wire() for lane in self.lanes)
