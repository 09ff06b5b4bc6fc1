"""Boolean gossip: an AND over the internal beliefs of the swarm, in Lamport epochs.

Each robot holds an epoch e (a Lamport counter) and bits z (one per class). Rolling the epoch sets
e <- e + 1 and z <- b_i. A message (e_j, z_j) from an older epoch is ignored (the authors AND such
bits in; we do not); one from a higher epoch is adopted: e <- e_j, z <- b_i AND z_j; one from the
same epoch is folded in: z <- z AND z_j AND b_i. A change of b_i within an epoch can only clear bits.
So epochs never decrease and within an epoch a bit only goes 1 -> 0; on a connected static graph
without rolls, z reaches the AND of the initial bits within the graph's diameter in rounds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..base import Message
from ..onehot import zero
from ..params import check, param
from ..wire import EPOCH_BYTES, bits_bytes


@dataclass(frozen=True)
class GossipMessage(Message):
    """(epoch, z). Size: header + epoch (u32) + M bits packed."""

    epoch: int = 0
    bits: tuple[bool, ...] = ()
    kind: ClassVar[str] = "gossip"

    def size_bytes(self) -> int:
        return self.HEADER_BYTES + EPOCH_BYTES + bits_bytes(len(self.bits))


@dataclass(frozen=True)
class GossipParams:
    """Boolean gossip and ESB's conclusion rule."""

    roll_s: float = param(0.8, "Epoch roll period (authors: 0.8).", "s", gt=0)
    merge_s: float = param(0.25, "Changes are rebroadcast at most this often (authors' merge: 0.25).", "s", gt=0)
    quiet_s: float = param(3.0, "ESB concludes once its gossip bits are unchanged this long (authors: 3).", "s", ge=0)
    check_s: float = param(0.4, "Conclusion check period (authors: 0.4).", "s", gt=0)
    min_neighbours: int = param(1, "Live neighbours needed to conclude.", "robots", ge=0)

    def __post_init__(self) -> None:
        check(self)


_MEMO_MAX = 4096  #: entries a memo below holds at most (M = 3 needs 8 + 64 + 512)
_AND_MEMO: dict = {}


def memo(table: dict, key, compute, limit: int = _MEMO_MAX):
    """``compute(key)``, remembered in ``table`` (Boolean vectors repeat: M = 3 has 8). Keys that are
    equal give equal results (a tuple of 1s and 0s equals one of bools, and so do their ANDs), so a
    hit is what computing would give; an unhashable key is computed each time; a table holding
    ``limit`` entries is emptied before it takes another."""
    try:
        hit = table.get(key)
    except TypeError:
        return compute(key)
    if hit is None:
        hit = compute(key)
        if len(table) >= limit:
            table.clear()
        table[key] = hit
    return hit


def _and_now(vectors) -> tuple[bool, ...]:
    return tuple(all(v) for v in zip(*vectors))


def _and(*vectors: tuple[bool, ...]) -> tuple[bool, ...]:
    """Element-wise AND (length of the shortest), as bools."""
    return memo(_AND_MEMO, vectors, _and_now)


class BooleanGossip:
    """One robot's gossip state. ``changed_s``: local time the bits last changed, seconds.

    ``dirty`` is set when the state changed in a way neighbours have not been told (adoption or a
    cleared bit); the owner of this object decides when to send ``message()`` and clears it.
    """

    def __init__(self, n_classes: int, now: float = 0.0):
        self.n_classes = int(n_classes)
        self.epoch = 0
        self.bits = zero(self.n_classes)
        self.changed_s = float(now)
        self.dirty = False

    def _set(self, now: float, bits: tuple[bool, ...]) -> bool:
        if bits == self.bits:
            return False
        self.bits = bits
        self.changed_s = float(now)
        return True

    def roll(self, now: float, b: tuple[bool, ...]) -> None:
        """Start a new epoch with the own internal belief."""
        self.epoch += 1
        self._set(now, tuple(bool(x) for x in b))
        self.dirty = False

    def receive(self, now: float, epoch: int, bits: tuple[bool, ...], b: tuple[bool, ...]) -> tuple[bool, bool]:
        """Fold in a neighbour's (epoch, bits); returns (adopted a higher epoch, bits changed)."""
        if epoch < self.epoch:
            return False, False
        adopted = epoch > self.epoch
        if adopted:
            self.epoch = int(epoch)
            new = _and(b, bits)
        else:
            new = _and(self.bits, bits, b)
        changed = self._set(now, new)
        if adopted or changed:
            self.dirty = True
        return adopted, changed

    def restrict(self, now: float, b: tuple[bool, ...]) -> bool:
        """Clear the bits the own internal belief no longer supports; returns True if any cleared."""
        changed = self._set(now, _and(self.bits, b))
        if changed:
            self.dirty = True
        return changed

    def message(self, sender: int) -> GossipMessage:
        return GossipMessage(sender=sender, epoch=self.epoch, bits=self.bits)
