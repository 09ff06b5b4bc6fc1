"""The authors' ESB (stage2/esb.py, ``ConsensusESB``): their Sample-and-Hold step and Boolean gossip, rule for rule.

Timers (local seconds): ``step`` every 0.5 (``esb_algorithm``), ``gossip.roll`` every 0.8
(``roll_epoch``, never restarted), ``gossip.reread`` every 0.25 (``bool_contribution``) and
``gossip.quiet`` every 0.4 (``check_quiet``). Messages: ``state`` (the held state, when the trigger
fires) and ``gossip`` (k, z). Where the authors read the robots in range from ground-truth positions,
this stack uses the robots it heard within ``neighbour_ttl_s`` and the last message each sent
(a robot heard but whose state or gossip never arrived reads as zeros, as the authors' default
message does); neighbours are taken in id order (the authors': by distance).

The step (``sample_step``): the disagreement s_s = sum_j ||I - I_j||^2 is computed with the held
state *before* the sample; the trigger fires when ||P - I||^2 >= sigma s_s (so s_s = 0 fires every
step); the Sample-and-Hold counter rule then runs on (the new I, s_s). The very first step sets
I = P whether or not it fires. s is z at every quiet check that finds the gossip quiet and z not
empty, and is cleared at every other check (the authors' ``latest_positive`` is reset to None there).
The anomaly is the authors' raw count; the view shows max(count, 0) / (max(count, 0) + half).
P is the authors' EWMA, whose alpha ramp restarts every 150 predictions (``smoothing.SawtoothEwma``).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from ..base import Action, Broadcast, Message, SetTimer
from ..belief.sample_hold import SampleHoldBelief, SampleHoldParams
from ..onehot import zero
from ..stack import STEP
from ..stacks import gossip_bits_only_fall_within_epoch, gossip_epoch_never_decreases, sync_cleared_only_when_unsupported
from ..stage1 import held_state_only_at_triggers
from ..sync.gossip import GossipMessage
from ..trigger import StateMessage
from ..wire import f32
from .gossip import AuthorsAnomalyParams, AuthorsGossip, AuthorsGossipParams
from .smoothing import AuthorsStack
from .stage1 import AuthorsTriggerParams, finding

GOSSIP_ROLL = "gossip.roll"
GOSSIP_REREAD = "gossip.reread"
GOSSIP_QUIET = "gossip.quiet"


def disagreement(I: np.ndarray, states: list[np.ndarray]) -> float:
    """s_s = sum over the given neighbour states of ||I - I_j||^2."""
    total = 0.0
    for x in states:
        d = I - x
        total += float(d @ d)
    return total


def self_error(P: np.ndarray, I: np.ndarray) -> float:
    """r_s = ||P - I||^2."""
    d = P - I
    return float(d @ d)


class AuthorsSampleHold(AuthorsStack):
    """The authors' Sample-and-Hold step shared by their ESB and ESI: held state, last states heard, counter rule;
    P is the authors' EWMA (``smoothing.SawtoothEwma``)."""

    COMPONENTS = {**AuthorsStack.COMPONENTS, "trigger": AuthorsTriggerParams, "belief": SampleHoldParams}

    def _init_components(self, now: float) -> None:
        r = self.params.belief
        self.rule = SampleHoldBelief(self.n_classes, r.tau, r.rho, r.hyst, r.tau_off, r.rho_off)
        self.held: np.ndarray | None = None
        self.fired = False
        self.n_i = 0.0
        self.E = 0.0
        self.live: tuple[int, ...] = ()
        self.last_state: dict[int, np.ndarray] = {}

    def _P(self) -> np.ndarray:
        P = self.ewma.value
        return np.zeros(self.n_classes) if P is None else P

    def _measure(self, now: float) -> np.ndarray:
        """Start a step: the live set, I on the first step, s_s (before the sample) and r_s; returns P."""
        self.live = tuple(self.table.live(now))
        P = self._P()
        if self.held is None:
            self.held = P.copy()
        states = [self.last_state.get(j, np.zeros(self.n_classes)) for j in self.live]
        self.n_i = disagreement(self.held, states)
        self.E = self_error(P, self.held)
        return P

    def _sample(self, P: np.ndarray) -> tuple[bool, ...]:
        """I <- P, then the counter rule on (I, s_s); returns b."""
        self.held = P.copy()
        return self.rule.update(self.held, self.n_i)

    def _held(self) -> np.ndarray:
        return np.zeros(self.n_classes) if self.held is None else self.held

    def _extra(self) -> dict[str, Any]:
        return {"fired": self.fired, "E": self.E, "n_i": self.n_i, "counts": tuple(self.rule.counter.counts),
                "live": self.live}


def esb_sync_only_when_quiet(proto, now, before, after, event, actions) -> str | None:
    """The authors' ESB sets s only at a quiet check, to z, with the gossip not updated for more than quiet_s."""
    if not after.s.any() or np.array_equal(before.s, after.s):
        return None
    if not (type(event).__name__ == "TimerFired" and event.name == GOSSIP_QUIET):
        return f"ESB set s on {type(event).__name__}"
    if tuple(after.s) != tuple(after.extra["bits"]):
        return "ESB set s to something other than its gossip bits"
    if not now - after.extra["last_update_s"] > proto.params.gossip.quiet_s:
        return "ESB set s before its gossip was quiet long enough"
    return None


class AuthorsESB(AuthorsSampleHold):
    """The authors' ESB: their event trigger, Sample-and-Hold and Boolean gossip, quirks included."""

    name: ClassVar[str] = "authors:esb"
    SYNCHRONIZES = True
    COMPONENTS = {**AuthorsSampleHold.COMPONENTS, "gossip": AuthorsGossipParams, "anomaly": AuthorsAnomalyParams}
    INVARIANTS = (
        finding(held_state_only_at_triggers, "the first step sets I = P even when sigma n_i > 0 keeps the trigger from firing"),
        finding(gossip_epoch_never_decreases, "a neighbour's epoch is adopted when it exceeds the epoch last published, "
                "not the one held, so a second neighbour in the same re-read can lower it"),
        finding(gossip_bits_only_fall_within_epoch, "an adoption resets z = b, also when the epoch it adopts is the one already held"),
        finding(sync_cleared_only_when_unsupported, "every quiet check that finds the gossip updated within quiet_s clears s"),
        esb_sync_only_when_quiet,
    )
    #: The kit's checks this stack fails, and the authors' rule behind each (docs/protocols.md).
    FINDINGS: ClassVar[dict[str, str]] = {
        "invariants": "our ESB invariants, each violation naming the authors' rule that breaks it",
        "agreement": "robots booting out of phase never conclude: every roll by the robot ahead is adopted by "
                     "the others and each adoption restarts their quiet timer (they do when all boot at t = 0)",
        "liveness": "the same under loss: out of phase, nobody's gossip is ever quiet for quiet_s",
    }

    def _init_components(self, now: float) -> None:
        super()._init_components(now)
        a = self.params.anomaly
        self.gossip = AuthorsGossip(self.n_classes, now, a.up, a.down)
        self.last_gossip: dict[int, tuple[int, tuple[bool, ...]]] = {}
        self.live_at_check: tuple[int, ...] = ()
        self.latest_positive_s: float | None = None

    def _timers(self):
        g = self.params.gossip
        return [(STEP, self.params.consensus.step_s), (GOSSIP_ROLL, g.roll_s), (GOSSIP_REREAD, g.reread_s),
                (GOSSIP_QUIET, g.check_s)]

    def _handlers(self):
        return {STEP: self._on_step, GOSSIP_ROLL: self._on_roll, GOSSIP_REREAD: self._on_reread, GOSSIP_QUIET: self._on_quiet}

    def _on_step(self, now: float) -> list[Action]:
        actions: list[Action] = [SetTimer(STEP, self.params.consensus.step_s)]
        P = self._measure(now)
        self.fired = self.E >= self.params.trigger.sigma * self.n_i
        if self.fired:
            b = self._sample(P)
            actions.append(Broadcast(StateMessage(sender=self.robot_id, seq=self._next_seq(), state=f32(self.held))))
        else:
            b = self.rule.update(self.held, self.n_i)
        return actions + self._set_b(b)

    def _on_roll(self, now: float) -> list[Action]:
        message = self.gossip.roll(now, self.b, self.robot_id)
        return [SetTimer(GOSSIP_ROLL, self.params.gossip.roll_s), Broadcast(message)]

    def _on_reread(self, now: float) -> list[Action]:
        default = (0, zero(self.n_classes))
        last = [(j, *self.last_gossip.get(j, default)) for j in self.table.live(now)]
        out = self.gossip.reread(now, last, self.b, self.robot_id)
        return [SetTimer(GOSSIP_REREAD, self.params.gossip.reread_s)] + [Broadcast(m) for m in out]

    def _on_quiet(self, now: float) -> list[Action]:
        actions: list[Action] = [SetTimer(GOSSIP_QUIET, self.params.gossip.check_s)]
        self.live_at_check = tuple(self.table.live(now))
        z = self.gossip.bits
        if self.gossip.quiet(now, self.params.gossip.quiet_s) and any(z):
            if self.latest_positive_s is None:
                self.latest_positive_s = now
            return actions + self._set_s(z)
        self.latest_positive_s = None
        return actions + self._set_s(zero(self.n_classes))

    def _receive(self, now: float, message: Message) -> list[Action]:
        if isinstance(message, StateMessage) and len(message.state) == self.n_classes:
            self.last_state[message.sender] = np.asarray(message.state, dtype=float)
        elif isinstance(message, GossipMessage) and len(message.bits) == self.n_classes:
            self.last_gossip[message.sender] = (int(message.epoch), tuple(bool(x) for x in message.bits))
        return []

    def _anomaly(self) -> float:
        c = max(0.0, self.gossip.anomaly_count)
        return c / (c + self.params.anomaly.half)

    def _extra(self) -> dict[str, Any]:
        extra = super()._extra()
        extra.update(
            epoch=self.gossip.epoch,
            bits=self.gossip.bits,
            published_epoch=self.gossip.published_epoch,
            last_update_s=self.gossip.last_update_s,
            live_at_check=self.live_at_check,
            anomaly_count=self.gossip.anomaly_count,
            latest_positive_s=self.latest_positive_s,
        )
        return extra
