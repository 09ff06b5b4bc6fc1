"""The paper's Stage-2 stacks: PureSH, ESB (ETC + SH + Boolean gossip), ESI (ETC + SH + IBS).

Message kinds: PureSH sends ``state`` every step; ESB sends ``state`` at trigger instants and
``gossip`` at epoch rolls and (coalesced, at most every ``gossip_merge_s``) when its bits or epoch
change; ESI sends only ``ibs`` - its held state with every lane piggybacked - at trigger instants and
after its own claims and commits (at the step), ``ibs_forward_s`` after its merged view learnt
something a neighbour lacks (coalesced), and at once when it hears a claim (to echo it, or to outbid
it with a greater concurrent one).

Timers: ``step`` (all), ``gossip.roll``, ``gossip.merge``, ``gossip.quiet`` (ESB), ``ibs.quiet`` and
``ibs.forward`` (ESI).

Each is a ``stage1.BeliefStack``: its Stage 1 is a component (``STAGE1``, Sample-and-Hold here) and
its Stage 2 comes in through the public hooks (``on_belief``, ``sync_step``, ``sync_receive``, its
timers). A subclass that sets only ``STAGE1`` runs the same Stage 2 over another Stage-1 rule (its
``COMPONENTS`` and ``INVARIANTS`` follow); see protocols/examples/esb_entropy.py.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from .anomaly import AnomalyCounter, AnomalyParams
from .base import Action, Broadcast, Message, SetTimer
from .belief.sample_hold import SampleHoldStage1
from .belief.stage import Stage1Step
from .onehot import one_hot, which
from .stage1 import BeliefStack
from .stack import STEP
from .sync.gossip import BooleanGossip, GossipMessage, GossipParams, memo
from .sync.ibs import FREE, Ibs, IbsMessage, IbsParams, Lane, merge_lane

GOSSIP_ROLL = "gossip.roll"
GOSSIP_MERGE = "gossip.merge"
GOSSIP_QUIET = "gossip.quiet"
IBS_QUIET = "ibs.quiet"
IBS_FORWARD = "ibs.forward"

_EPS_S = 1e-9


def _name(event) -> str:
    return type(event).__name__


def _became_set(before, after) -> bool:
    return bool(after.s.any()) and not np.array_equal(before.s, after.s)


def sync_cleared_only_when_unsupported(proto, now, before, after, event, actions) -> str | None:
    """s drops to empty only once the own b no longer supports it."""
    if before.s.any() and not after.s.any() and _name(event) != "Started" and (before.s & after.b).any():
        return "synchronized belief cleared while the internal belief still supports it"
    return None


# --------------------------------------------------------------------------- PureSH


def sync_is_internal(proto, now, before, after, event, actions) -> str | None:
    """PureSH: s = b at all times."""
    return None if np.array_equal(after.s, after.b) else "PureSH synchronized belief differs from its internal belief"


class PureSH(BeliefStack):
    """Sample-and-Hold with s_i = b_i; broadcasts its held state every step (no ETC)."""

    name: ClassVar[str] = "pure_sh"
    STAGE1 = SampleHoldStage1
    ETC: ClassVar[bool] = False
    SYNCHRONIZES = True
    SYNC_INVARIANTS = (sync_is_internal,)

    def on_belief(self, now: float, b: tuple[bool, ...] | None) -> list[Action]:
        """s follows b."""
        if b is None:
            return []
        return self._set_b(b) + self._set_s(b)


# --------------------------------------------------------------------------- ESB


def gossip_epoch_never_decreases(proto, now, before, after, event, actions) -> str | None:
    if _name(event) != "Started" and after.extra["epoch"] < before.extra["epoch"]:
        return f"gossip epoch fell from {before.extra['epoch']} to {after.extra['epoch']}"
    return None


def gossip_bits_only_fall_within_epoch(proto, now, before, after, event, actions) -> str | None:
    if _name(event) == "Started" or after.extra["epoch"] != before.extra["epoch"]:
        return None
    if any(a and not b for a, b in zip(after.extra["bits"], before.extra["bits"])):
        return f"gossip bit rose within epoch {after.extra['epoch']}"
    return None


def esb_sync_only_when_quiet(proto, now, before, after, event, actions) -> str | None:
    """s is set only at a quiet check, to the gossip bits, after they sat unchanged long enough."""
    if not _became_set(before, after):
        return None
    p = proto.params.gossip
    if not (_name(event) == "TimerFired" and event.name == GOSSIP_QUIET):
        return f"ESB set s on {_name(event)}"
    if tuple(after.s) != tuple(after.extra["bits"]):
        return "ESB set s to something other than its gossip bits"
    if now - after.extra["bits_changed_s"] < p.quiet_s - _EPS_S:
        return "ESB set s before its gossip bits were quiet long enough"
    if len(after.extra["live_at_check"]) < p.min_neighbours:
        return "ESB set s with too few live neighbours"
    return None


_GOSSIP_TERMS: dict = {}


def _gossip_terms(key) -> tuple[tuple[bool, ...], int, int]:
    """(bits as bools, classes they assert that b rejects, classes both assert) of (bits, b)."""
    raw, b = key
    bits = tuple(bool(x) for x in raw)
    return bits, sum(1 for z, y in zip(bits, b) if z and not y), sum(1 for z, y in zip(bits, b) if z and y)


class ESB(BeliefStack):
    """Event trigger + Sample-and-Hold + Boolean gossip; anomaly by the counter rule.

    Stage 2 state: ``gossip`` (``BooleanGossip``), ``anomaly`` (``AnomalyCounter``), ``live_at_check``.
    """

    name: ClassVar[str] = "esb"
    STAGE1 = SampleHoldStage1
    ETC: ClassVar[bool] = True
    SYNCHRONIZES = True
    SYNC_INVARIANTS = (
        gossip_epoch_never_decreases,
        gossip_bits_only_fall_within_epoch,
        esb_sync_only_when_quiet,
        sync_cleared_only_when_unsupported,
    )
    SYNC_COMPONENTS = {"gossip": GossipParams, "anomaly": AnomalyParams}

    def _init_components(self, now: float) -> None:
        super()._init_components(now)
        a = self.params.anomaly
        self.gossip = BooleanGossip(self.n_classes, now)
        self.anomaly = AnomalyCounter(a.up, a.down, a.half)
        self._counted: dict[int, int] = {}
        self._merge_pending = False
        self.live_at_check: tuple[int, ...] = ()

    def _timers(self):
        g = self.params.gossip
        return [(STEP, self.params.consensus.step_s), (GOSSIP_ROLL, g.roll_s), (GOSSIP_QUIET, g.check_s)]

    def _handlers(self):
        return {STEP: self._on_step, GOSSIP_ROLL: self._on_roll, GOSSIP_MERGE: self._on_merge, GOSSIP_QUIET: self._on_quiet}

    def _schedule_merge(self) -> list[Action]:
        if self._merge_pending or not self.gossip.dirty:
            return []
        self._merge_pending = True
        return [SetTimer(GOSSIP_MERGE, self.params.gossip.merge_s)]

    def sync_step(self, now: float, step: Stage1Step) -> list[Action]:
        """Drop from the gossip bits the classes b rejects; announce a change (merge timer)."""
        self.gossip.restrict(now, self.b)
        return self._schedule_merge()

    def _on_roll(self, now: float) -> list[Action]:
        self.gossip.roll(now, self.b)
        return [SetTimer(GOSSIP_ROLL, self.params.gossip.roll_s), Broadcast(self.gossip.message(self.robot_id))]

    def _on_merge(self, now: float) -> list[Action]:
        self._merge_pending = False
        if not self.gossip.dirty:
            return []
        self.gossip.dirty = False
        return [Broadcast(self.gossip.message(self.robot_id))]

    def _on_quiet(self, now: float) -> list[Action]:
        p = self.params.gossip
        actions: list[Action] = [SetTimer(GOSSIP_QUIET, p.check_s)]
        self.live_at_check = tuple(self.table.live(now))
        z = self.gossip.bits
        if (
            any(z)
            and now - self.gossip.changed_s >= p.quiet_s
            and len(self.live_at_check) >= p.min_neighbours
        ):
            actions += self._set_s(z)
        return actions

    def sync_receive(self, now: float, message: Message) -> list[Action]:
        """Count a neighbour's gossip towards the anomaly (once per epoch) and merge it."""
        if not (isinstance(message, GossipMessage) and len(message.bits) == self.n_classes):
            return []
        b = self.b
        bits, disagreements, agreements = memo(_GOSSIP_TERMS, (message.bits, b), _gossip_terms)
        epoch = message.epoch
        if epoch >= self.gossip.epoch and self._counted.get(message.sender, -1) < epoch:
            self._counted[message.sender] = epoch
            self.anomaly.observe(disagreements=disagreements, agreements=agreements)
        adopted, _ = self.gossip.receive(now, epoch, bits, b)
        if adopted:
            return [SetTimer(GOSSIP_ROLL, self.params.gossip.roll_s), *self._schedule_merge()]
        return self._schedule_merge()

    def _anomaly(self) -> float:
        return self.anomaly.likelihood

    def _extra(self) -> dict[str, Any]:
        extra = super()._extra()
        extra.update(
            epoch=self.gossip.epoch,
            bits=self.gossip.bits,
            bits_changed_s=self.gossip.changed_s,
            live_at_check=self.live_at_check,
            anomaly_count=self.anomaly.count,
        )
        return extra


# --------------------------------------------------------------------------- ESI


def _lanes(view) -> list[Lane]:
    return [Lane.from_wire(w) for w in view.extra["lanes"]]


def ibs_keys_never_decrease(proto, now, before, after, event, actions) -> str | None:
    if _name(event) == "Started":
        return None
    for k, (a, b) in enumerate(zip(_lanes(before), _lanes(after))):
        if b.key < a.key:
            return f"lane {k} (epoch, owner) fell from {a.key} to {b.key}"
    return None


def ibs_members_change_only_by_owner(proto, now, before, after, event, actions) -> str | None:
    """On receipt a lane becomes exactly the merge; otherwise its members change only in a commit by
    the robot holding the token, and only by that robot's own id."""
    if _name(event) == "Started":
        return None
    me = proto.robot_id
    message = getattr(event, "message", None)
    for k, (a, b) in enumerate(zip(_lanes(before), _lanes(after))):
        if isinstance(message, IbsMessage) and message.sender != me and len(message.lanes) == len(after.extra["lanes"]):
            expected = merge_lane(a, Lane.from_wire(message.lanes[k]))
            if b != expected:
                return f"lane {k} after a message is not the merge of the two copies"
        elif b.members != a.members:
            if a.owner != me:
                return f"lane {k} membership changed while robot {me} did not hold its token"
            if not (a.members ^ b.members) <= {me}:
                return f"lane {k}: robot {me} edited another robot's membership"
    return None


def esi_sync_only_when_concluded(proto, now, before, after, event, actions) -> str | None:
    """s is set only at a quiet check, after the quiet and stable windows, with no token held, to the
    lane listing the robot and every live neighbour."""
    if not _became_set(before, after):
        return None
    p = proto.params.ibs
    if not (_name(event) == "TimerFired" and event.name == IBS_QUIET):
        return f"ESI set s on {_name(event)}"
    lanes = _lanes(after)
    if any(lane.owner != FREE for lane in lanes):
        return "ESI set s while a token was held"
    if now - after.extra["view_changed_s"] < p.quiet_s + p.stable_s - _EPS_S:
        return "ESI set s before its quiet and stable windows passed"
    live = set(after.extra["live_at_check"])
    if len(live) < p.min_neighbours:
        return "ESI set s with too few live neighbours"
    k = which(after.s)
    if k is None or not (live | {proto.robot_id}) <= lanes[k].members:
        return "ESI set s to a lane that does not list it and all its live neighbours"
    return None


def _lists_another(members: frozenset[int], me: int) -> bool:
    """``members - {me}`` is not empty (without building it)."""
    return len(members) > (1 if me in members else 0)


class ESI(BeliefStack):
    """Event trigger + Sample-and-Hold + Integrated Belief Synchronizer; anomaly from the largest lane.

    Its ``ibs`` messages carry the Stage-1 value (``PIGGYBACK``): it sends and reads no ``state``.
    Stage 2 state: ``ibs`` (``Ibs``), ``anomaly`` (``AnomalyCounter``), ``result``, ``live_at_check``.
    """

    name: ClassVar[str] = "esi"
    STAGE1 = SampleHoldStage1
    ETC: ClassVar[bool] = True
    PIGGYBACK: ClassVar[bool] = True
    SYNCHRONIZES = True
    SYNC_INVARIANTS = (
        ibs_keys_never_decrease,
        ibs_members_change_only_by_owner,
        esi_sync_only_when_concluded,
        sync_cleared_only_when_unsupported,
    )
    SYNC_COMPONENTS = {"ibs": IbsParams, "anomaly": AnomalyParams}

    def _init_components(self, now: float) -> None:
        super()._init_components(now)
        i, a = self.params.ibs, self.params.anomaly
        self.ibs = Ibs(self.robot_id, self.n_classes, i.settle_s, i.lease_s, now)
        self.anomaly = AnomalyCounter(a.up, a.down, a.half)
        self.result: int | None = None
        self.result_since: float | None = None
        self.live_at_check: tuple[int, ...] = ()
        self._forward_pending = False

    def _timers(self):
        return [(STEP, self.params.consensus.step_s), (IBS_QUIET, self.params.ibs.check_s)]

    def _handlers(self):
        return {STEP: self._on_step, IBS_QUIET: self._on_quiet, IBS_FORWARD: self._on_forward}

    def _on_forward(self, now: float) -> list[Action]:
        self._forward_pending = False
        return [Broadcast(self._message())] if self.ibs.dirty else []

    def _message(self) -> IbsMessage:
        self.ibs.dirty = False
        state = self.stage1.shared()
        return IbsMessage(sender=self.robot_id, seq=self._next_seq(), state=state, lanes=self.ibs.wire())

    def sync_step(self, now: float, step: Stage1Step) -> list[Action]:
        """Claim or commit lanes as b wants, count the anomaly, and send when Stage 1 shares or the
        lanes changed."""
        self.ibs.step(now, which(self.b), self.stage1.live)
        k = self.ibs.largest()
        if k is not None and _lists_another(self.ibs.lanes[k].members, self.robot_id):
            if self.b[k]:
                self.anomaly.observe(agreements=1)
            else:
                self.anomaly.observe(disagreements=1)
        if step.share or self.ibs.dirty:
            return [Broadcast(self._message())]
        return []

    def _on_quiet(self, now: float) -> list[Action]:
        p = self.params.ibs
        actions: list[Action] = [SetTimer(IBS_QUIET, p.check_s)]
        self.live_at_check = tuple(self.table.live(now))
        if now - self.ibs.changed_s < p.quiet_s:
            self.result, self.result_since = None, None
            return actions
        r = self.ibs.result(self.live_at_check)
        if r != self.result or self.result_since is None:
            self.result, self.result_since = r, now
        if (
            r is not None
            and now - self.result_since >= p.stable_s
            and self.ibs.tokens_free()
            and len(self.live_at_check) >= p.min_neighbours
        ):
            actions += self._set_s(one_hot(r, self.n_classes))
        return actions

    def sync_receive(self, now: float, message: Message) -> list[Action]:
        """Store the piggybacked Stage-1 value, merge the lanes; answer a claim at once, forward news later."""
        if not (isinstance(message, IbsMessage) and len(message.lanes) == self.n_classes):
            return []
        self.stage1.offer(now, message.sender, message.seq, message.state)
        reply = self.ibs.merge(now, message.sender, [Lane.from_wire(w) for w in message.lanes])
        if reply:
            return [Broadcast(self._message())]
        if self.ibs.dirty and not self._forward_pending:
            self._forward_pending = True
            return [SetTimer(IBS_FORWARD, self.params.ibs.forward_s)]
        return []

    def _anomaly(self) -> float:
        return self.anomaly.likelihood

    def _extra(self) -> dict[str, Any]:
        extra = super()._extra()
        extra.update(
            lanes=self.ibs.wire(),
            view_changed_s=self.ibs.changed_s,
            claims=tuple(sorted(self.ibs.claims)),
            result=self.result,
            live_at_check=self.live_at_check,
            anomaly_count=self.anomaly.count,
        )
        return extra
