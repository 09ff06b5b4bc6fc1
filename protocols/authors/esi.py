"""The authors' ESI (stage2/esi.py, ``ConsensusESI``): their extended trigger, Sample-and-Hold and IBS, rule for rule.

Timers (local seconds): ``step`` every 0.5 (``esi_algorithm``) and ``ibs.quiet`` every 0.4
(``check_quiet``). One message kind, ``ibs`` (P and every lane the robot sees), published at every
fired step except the one where a claim settles. Where the authors read the robots in range from
ground-truth positions, this stack uses the robots it heard within ``neighbour_ttl_s`` and the last
message each sent.

A step computes s_s (with the held state before the sample) and r_s = ||P - I||^2 as ESB does, and
the view (``ibs.swarm_view``). It fires when r_s >= sigma s_s, *or* no robot in range appears in any
lane (``help_flag``), *or* the robot is in no lane, *or* (c95134a) it holds a token in the view. A
step that does not fire does nothing else: no sample, no belief update (the hysteresis counts
freeze), no message. A fired step samples I = P, runs the counter rule on (I, s_s) and edits one
lane (``ibs``). The very first step sets I = P whether or not it fires.

s is set at a quiet check that concludes with no token held: to the lane that lists the robot and
every robot in range (the lowest such lane when several do: the authors publish them all, our
beliefs are one-hot), or cleared when none does. A check that does not conclude leaves s as it is.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from ..base import Action, Broadcast, Message, SetTimer
from ..onehot import one_hot
from ..stack import STEP
from ..stacks import ibs_keys_never_decrease, sync_cleared_only_when_unsupported
from ..stage1 import held_state_only_at_triggers
from ..sync.ibs import FREE, Lane
from ..wire import f32
from .esb import AuthorsSampleHold, finding
from .ibs import (AuthorsIbsParams, AuthorsTokens, PiggybackMessage, QuietTracker, edit_without_tokens, empty_lanes,
                  lane_results, swarm_view)

IBS_QUIET = "ibs.quiet"


def esi_sync_only_when_concluded(proto, now, before, after, event, actions) -> str | None:
    """The authors' ESI sets s only at a quiet check, after the quiet and stable windows, with no token in its view."""
    if not after.s.any() or np.array_equal(before.s, after.s):
        return None
    if not (type(event).__name__ == "TimerFired" and event.name == IBS_QUIET):
        return f"ESI set s on {type(event).__name__}"
    lanes = [Lane.from_wire(w) for w in after.extra["lanes"]]
    if any(lane.owner != FREE for lane in lanes):
        return "ESI set s while a token was held in its view"
    k = int(np.argmax(after.s))
    region = set(after.extra["live_at_check"]) | {proto.robot_id}
    if not region <= lanes[k].members:
        return "ESI set s to a lane that does not list it and every robot in range"
    return None


class AuthorsESI(AuthorsSampleHold):
    """The authors' ESI: extended trigger, Sample-and-Hold on fired steps only, the recomputed IBS view."""

    name: ClassVar[str] = "authors:esi"
    SYNCHRONIZES = True
    COMPONENTS = {**AuthorsSampleHold.COMPONENTS, "ibs": AuthorsIbsParams}
    INVARIANTS = (
        finding(held_state_only_at_triggers, "the first step sets I = P even when no trigger condition holds"),
        finding(ibs_keys_never_decrease, "the view is recomputed from the robots in range and the own last message, "
                "so it goes back when the robot carrying the top key leaves range"),
        finding(sync_cleared_only_when_unsupported, "s follows the lanes that list the robot and every robot in range, "
                "not the internal belief"),
        esi_sync_only_when_concluded,
    )
    #: The kit's checks this stack fails, and the authors' rule behind each (docs/protocols.md).
    FINDINGS: ClassVar[dict[str, str]] = {
        "invariants": "our ESI invariants, each violation naming the authors' rule that breaks it",
        "specs": "the Sample-and-Hold counter specification: a step on which the extended trigger does not fire "
                 "skips the counter rule, so the counts freeze where the rule would move them",
    }

    def _init_components(self, now: float) -> None:
        super()._init_components(now)
        self.last_lanes: dict[int, tuple[Lane, ...]] = {}
        self.own_lanes = empty_lanes(self.n_classes)
        self.tokens = AuthorsTokens(self.n_classes)
        self.quiet = QuietTracker()
        self.view_lanes = empty_lanes(self.n_classes)
        self.edit = ""
        self.live_at_check: tuple[int, ...] = ()
        self.latest_positive_s: float | None = None

    def _timers(self):
        return [(STEP, self.params.consensus.step_s), (IBS_QUIET, self.params.ibs.check_s)]

    def _handlers(self):
        return {STEP: self._on_step, IBS_QUIET: self._on_quiet}

    def _has_token(self, robot: int) -> bool:
        limit = self.params.ibs.token_ids
        return limit == 0 or robot < limit

    def _view(self, live) -> tuple[Lane, ...]:
        messages = [self.own_lanes] + [self.last_lanes[j] for j in live if j in self.last_lanes]
        self.view_lanes = swarm_view(messages, self.n_classes)
        return self.view_lanes

    def _publish(self, P: np.ndarray, lanes: tuple[Lane, ...]) -> Broadcast:
        self.own_lanes = lanes
        return Broadcast(PiggybackMessage(sender=self.robot_id, state=f32(P), lanes=tuple(l.wire() for l in lanes)))

    def _on_step(self, now: float) -> list[Action]:
        actions: list[Action] = [SetTimer(STEP, self.params.consensus.step_s)]
        p = self.params
        P = self._measure(now)
        view = self._view(self.live)
        me = self.robot_id
        tokened = [j for j in self.live if self._has_token(j)]
        help_flag = not any(j in lane.members for j in tokened for lane in view)
        informed = any(me in lane.members for lane in view)
        holds = p.ibs.version == "c95134a" and any(lane.owner == me for lane in view)
        self.fired = self.E >= p.trigger.sigma * self.n_i or help_flag or not informed or holds
        self.edit = ""
        if not self.fired:
            return actions
        actions += self._set_b(self._sample(P))
        held = [k for k, lane in enumerate(view) if lane.owner == me] if p.ibs.version == "c95134a" else []
        k = held[0] if held else int(np.argmax(P))
        if not self._has_token(me):
            self.edit = "no token"
            return actions
        want = bool(self.b[k])
        if p.ibs.version == "c95134a":
            self.edit, lanes = self.tokens.edit(view, me, k, want)
            if lanes is None:
                return actions
        else:
            self.edit, lanes = "view", edit_without_tokens(view, me, k, want)
        return actions + [self._publish(P, lanes)]

    def _on_quiet(self, now: float) -> list[Action]:
        p = self.params.ibs
        actions: list[Action] = [SetTimer(IBS_QUIET, p.check_s)]
        self.live_at_check = tuple(self.table.live(now))
        view = self._view(self.live_at_check)
        region = {j for j in self.live_at_check if self._has_token(j)}
        if self._has_token(self.robot_id):
            region.add(self.robot_id)
        result = lane_results(view, region)
        if not self.quiet.check(now, view, result, p.quiet_s, p.stable_s):
            return actions
        if any(lane.owner != FREE for lane in view):
            return actions
        if any(result):
            if self.latest_positive_s is None:
                self.latest_positive_s = now
            return actions + self._set_s(one_hot(result.index(True), self.n_classes))
        self.latest_positive_s = None
        return actions + self._set_s(one_hot(None, self.n_classes))

    def _receive(self, now: float, message: Message) -> list[Action]:
        if not (isinstance(message, PiggybackMessage) and len(message.lanes) == self.n_classes
                and len(message.state) == self.n_classes):
            return []
        self.last_state[message.sender] = np.asarray(message.state, dtype=float)
        self.last_lanes[message.sender] = tuple(Lane.from_wire(w) for w in message.lanes)
        self._view(self.table.live(now))
        return []

    def _extra(self) -> dict[str, Any]:
        extra = super()._extra()
        extra.update(
            lanes=tuple(lane.wire() for lane in self.view_lanes),
            own_lanes=tuple(lane.wire() for lane in self.own_lanes),
            record=tuple(self.tokens.record),
            edit=self.edit,
            live_at_check=self.live_at_check,
            latest_positive_s=self.latest_positive_s,
        )
        return extra
