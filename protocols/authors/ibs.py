"""The authors' Integrated Belief Synchronizer (stage2/esi.py: ``get_swarm_state``, the lane edits of
``esi_algorithm``, ``check_quiet``), in both stored versions.

*The view* is recomputed at every use from the last message of every robot in range and the robot's
own last published message: per lane, the greatest (epoch, owner) - a free token ranks lowest - and
the union of the members of every message that carries exactly that key. Nothing is kept between
uses, so the view goes back when the robot that carried the top key leaves range.

*Edits* touch one lane, k: the lane whose token the robot holds, else argmax P (c95134a); always
argmax P (5c8d1c2). In **c95134a** a robot whose membership of a free lane k disagrees with b[k]
claims it (epoch max(own, seen) + 1, itself as owner, members kept); at its next fired step it lets
the claim settle (and publishes nothing); at the one after it commits (epoch + 1, token released,
itself added if b[k], else removed), with no echo from its neighbours and no lease. Every other fired
step publishes the view as it is. In **5c8d1c2** nobody ever claims: a robot adds itself to lane k
if b[k] or removes itself if not, at the key it sees, and publishes the view; merged by union at
equal keys, a removal is undone by any neighbour that still lists it.

*Conclusion* (``QuietTracker``): the view's key (owner, epoch, members of every lane) unchanged for
more than ``quiet_s``, then the per-lane result - does the lane list the robot and every robot in
range - unchanged for more than ``stable_s``, then no token held in the view.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Iterable, Sequence

from ..base import Message
from ..params import check, param
from ..sync.ibs import FREE, Lane
from ..wire import F32_BYTES

VERSIONS = ("c95134a", "5c8d1c2")


@dataclass(frozen=True)
class AuthorsIbsParams:
    """The authors' IBS and ESI conclusion (stage2/esi.py)."""

    quiet_s: float = param(2.0, "The view unchanged for more than this (authors: 2) ...", "s", ge=0)
    stable_s: float = param(1.0, "... then the per-lane result unchanged for more than this (authors: 1).", "s", ge=0)
    check_s: float = param(0.4, "Conclusion check period (authors: 0.4).", "s", gt=0)
    version: str = param("c95134a", "Stored esi.py to follow: c95134a (claim, settle, commit) or 5c8d1c2 (no tokens).",
                         choices=VERSIONS)
    token_ids: int = param(0, "Only robots with an id below this carry a membership token; 0 = all "
                           "(the authors' one-character tokens cover 16 robots).", "robots", ge=0, le=65535)

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class PiggybackMessage(Message):
    """The authors' ``Piggybacksdtec``: the sender's P (float32) and every lane it sees.

    Size as the authors' message: header + M float32 + per lane owner (int32) + epoch (int32) + the
    members string twice (``int_`` and ``bint_``: a 4-byte length and one character per member).
    """

    state: tuple[float, ...] = ()
    lanes: tuple[tuple[int, int, tuple[int, ...]], ...] = ()
    kind: ClassVar[str] = "ibs"

    def size_bytes(self) -> int:
        lanes = sum(4 + 4 + 2 * (4 + len(m)) for _, _, m in self.lanes)
        return self.HEADER_BYTES + F32_BYTES * len(self.state) + lanes


def empty_lanes(n_classes: int) -> tuple[Lane, ...]:
    return tuple(Lane() for _ in range(n_classes))


def swarm_view(messages: Iterable[Sequence[Lane]], n_classes: int) -> tuple[Lane, ...]:
    """Per lane, the greatest (epoch, owner) among ``messages`` and the union of the members of those that carry it."""
    messages = [tuple(m) for m in messages]
    out = []
    for k in range(n_classes):
        best = (0, FREE)
        for lanes in messages:
            if lanes[k].key > best:
                best = lanes[k].key
        members: set[int] = set()
        for lanes in messages:
            if lanes[k].key == best:
                members |= lanes[k].members
        out.append(Lane(best[0], best[1], frozenset(members)))
    return tuple(out)


def replace(lanes: Sequence[Lane], k: int, lane: Lane) -> tuple[Lane, ...]:
    return tuple(lane if i == k else x for i, x in enumerate(lanes))


class AuthorsTokens:
    """The per-robot token bookkeeping of c95134a: ``record[k]`` (None, the claimed epoch, or minus it
    once settled) and ``epoch_local[k]`` (the last epoch the robot wrote on lane k)."""

    def __init__(self, n_classes: int):
        self.record: list[int | None] = [None] * n_classes
        self.epoch_local = [0] * n_classes

    def next_epoch(self, k: int, observed: int) -> int:
        e = max(self.epoch_local[k], int(observed)) + 1
        self.epoch_local[k] = e
        return e

    def edit(self, view: tuple[Lane, ...], me: int, k: int, want: bool) -> tuple[str, tuple[Lane, ...] | None]:
        """c95134a's edit of lane k at a fired step: ('settle', None), ('commit' | 'claim' | 'view', lanes to publish)."""
        for kk, lane in enumerate(view):
            if self.record[kk] is not None and lane.owner != me:
                self.record[kk] = None
        lane = view[k]
        if lane.owner == me:
            if self.record[k] == lane.epoch:
                self.record[k] = -lane.epoch
                return "settle", None
            members = lane.members | {me} if want else lane.members - {me}
            self.record[k] = None
            return "commit", replace(view, k, Lane(self.next_epoch(k, lane.epoch), FREE, frozenset(members)))
        if lane.owner == FREE and (me in lane.members) != want:
            epoch = self.next_epoch(k, lane.epoch)
            self.record[k] = epoch
            return "claim", replace(view, k, Lane(epoch, me, lane.members))
        return "view", view


def edit_without_tokens(view: tuple[Lane, ...], me: int, k: int, want: bool) -> tuple[Lane, ...]:
    """5c8d1c2's edit of lane k: add or remove the robot at the key it sees (the token is always free)."""
    lane = view[k]
    if lane.owner not in (FREE, me):
        return view
    members = lane.members | {me} if want else lane.members - {me}
    return replace(view, k, Lane(lane.epoch, lane.owner, frozenset(members)))


def lane_results(view: Sequence[Lane], region: set[int]) -> tuple[bool, ...]:
    """Per lane: does it list every robot of ``region`` (the robot and those in range)?"""
    return tuple(bool(lane.members) and bool(region) and region <= lane.members for lane in view)


class QuietTracker:
    """``check_quiet``'s gates; ``check`` returns True when the robot may conclude (publish its result)."""

    def __init__(self) -> None:
        self.key: tuple | None = None
        self.changed_s: float | None = None
        self.quiet_since: float | None = None
        self.stable_since: float | None = None
        self.prev: tuple[bool, ...] | None = None

    def check(self, now: float, view: Sequence[Lane], result: tuple[bool, ...], quiet_s: float, stable_s: float) -> bool:
        key = tuple((lane.owner, lane.epoch, tuple(sorted(lane.members))) for lane in view)
        if key != self.key:
            self.key, self.changed_s = key, now
            quiet = False
        else:
            quiet = self.changed_s is not None and now - self.changed_s > quiet_s
        if not quiet:
            self.quiet_since = self.stable_since = None
            self.prev = result
            return False
        if self.quiet_since is None:
            self.quiet_since = self.stable_since = now
            self.prev = result
            return False
        if result == self.prev:
            return now - self.stable_since > stable_s
        self.prev, self.stable_since = result, now
        return False
