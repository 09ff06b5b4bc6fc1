"""The authors' Boolean gossip (stage2/esb.py: ``roll_epoch``, ``bool_contribution``, ``check_quiet``).

One robot holds an epoch k, bits z (one per class), the epoch it last published, the time
``last_update_s`` its gossip last moved (seconds, local) and a raw anomaly count. Its rules, as the
authors wrote them:

* *roll* (every ``roll_s``): k <- k + 1, z <- b, publish (k, z); ``last_update`` moves only if z changed.
* *re-read* (every ``reread_s``): for every neighbour in range, in turn, its *last* message (epoch 0
  and no bits for one never heard): if the epoch this robot last published is below the neighbour's,
  adopt it (k <- k_j, z <- b); count the anomaly (``up`` per class the neighbour asserts and z rejects,
  then ``-down`` per class both assert while the count is >= 0); z <- z AND z_j, whatever the epoch
  (older epochs included). A neighbour that changed z, or whose epoch was adopted, makes the robot
  publish (k, z) and reset ``last_update`` - an adoption that changes no bit resets it too.
  The epoch compared with is the one published *before* the re-read began (the authors read their
  own message back from its topic), so two neighbours of higher epochs in one re-read are both
  adopted, the second resetting z = b again - and may lower k.
* *quiet*: ``last_update`` older than ``quiet_s`` (strictly) and z not empty.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..onehot import zero
from ..params import check, param
from ..sync.gossip import GossipMessage


@dataclass(frozen=True)
class AuthorsGossipParams:
    """The authors' Boolean gossip and ESB conclusion (stage2/esb.py timers and constants)."""

    roll_s: float = param(0.8, "Epoch roll period (authors: 0.8).", "s", gt=0)
    reread_s: float = param(0.25, "Period of the re-read of every in-range neighbour's last message (authors: 0.25).", "s",
                             gt=0, le=3600)
    quiet_s: float = param(3.0, "Conclude once the gossip was not updated for more than this (authors: 3).", "s", ge=0)
    check_s: float = param(0.4, "Quiet check period (authors: 0.4).", "s", gt=0)

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class AuthorsAnomalyParams:
    """The authors' raw anomaly counter (ESB's ``defaulter_count``) and the squashing of the view."""

    up: float = param(2.0, "Count added per class a neighbour asserts and the own bits reject (authors: 2).", ge=0)
    down: float = param(1.0, "Count removed per class both assert, while the count is >= 0 (authors: 1).", ge=0)
    half: float = param(10.0, "Count shown as likelihood 0.5 (the authors keep the raw count only).", gt=0)

    def __post_init__(self) -> None:
        check(self)


def _and(a: tuple[bool, ...], b: tuple[bool, ...]) -> tuple[bool, ...]:
    return tuple(x and y for x, y in zip(a, b))


class AuthorsGossip:
    """One robot's gossip state under the authors' rules; times are local seconds."""

    def __init__(self, n_classes: int, now: float = 0.0, up: float = 2.0, down: float = 1.0):
        self.n_classes = int(n_classes)
        self.epoch = 0
        self.bits = zero(self.n_classes)
        self.published_epoch = 0
        self.last_update_s = float(now)
        self.up, self.down = float(up), float(down)
        self.anomaly_count = 0.0

    def message(self, sender: int) -> GossipMessage:
        return GossipMessage(sender=sender, epoch=self.epoch, bits=self.bits)

    def roll(self, now: float, b: tuple[bool, ...], sender: int) -> GossipMessage:
        """Next epoch with z = b; returns the message to publish."""
        self.epoch += 1
        b = tuple(bool(x) for x in b)
        if b != self.bits:
            self.last_update_s = float(now)
        self.bits = b
        self.published_epoch = self.epoch
        return self.message(sender)

    def _count(self, theirs: tuple[bool, ...]) -> None:
        for z, t in zip(self.bits, theirs):
            if t and not z:
                self.anomaly_count += self.up
        for z, t in zip(self.bits, theirs):
            if t and z and self.anomaly_count >= 0:
                self.anomaly_count -= self.down

    def reread(self, now: float, last: list[tuple[int, bool, tuple[bool, ...]]], b: tuple[bool, ...],
               sender: int) -> list[GossipMessage]:
        """Fold in each neighbour's last (epoch, bits), in the order given; returns what to publish
        (one message per neighbour that changed the bits or whose epoch was adopted)."""
        ref = self.published_epoch
        out: list[GossipMessage] = []
        for _, epoch, theirs in last:
            adopted = ref < epoch
            if adopted:
                self.epoch = int(epoch)
                self.bits = tuple(bool(x) for x in b)
            self._count(theirs)
            new = _and(self.bits, theirs)
            changed = new != self.bits
            self.bits = new
            if changed or adopted:
                out.append(self.message(sender))
                self.last_update_s = float(now)
        if out:
            self.published_epoch = out[-1].epoch
        return out

    def quiet(self, now: float, quiet_s: float) -> bool:
        """The authors' quiet test: ``last_update`` more than ``quiet_s`` old."""
        return now - self.last_update_s > quiet_s
