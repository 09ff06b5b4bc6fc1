"""Stage-1-only stacks: internal belief b_i, no synchronized belief (s_i stays empty).

``SampleHold`` is also the base of PureSH, ESB and ESI: a consensus step samples P_i into I_i when
the event trigger fires, then applies the Sample-and-Hold counter rule to (I_i, n_i). Without
event-triggered communication (``ETC = False``, the Stage-1 and PureSH setting) it broadcasts I_i
every step; with it, only at trigger instants.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from .base import Action, Broadcast, Message, SetTimer
from .belief.averaging import AverageMessage, AveragingBelief, AveragingParams
from .belief.entropy import EntropyFusionBelief, EntropyMessage, EntropyParams
from .belief.sample_hold import SampleHoldBelief, SampleHoldParams
from .belief.variance import NeighbourVarianceBelief, PredictionMessage, VarianceParams
from .stack import STEP, Stack
from .trigger import EventTrigger, StateMessage, TriggerParams
from .wire import f32


def no_sync_belief(proto, now, before, after, event, actions) -> str | None:
    """Stage-1 stacks never set s."""
    return "a Stage-1 stack set its synchronized belief" if after.s.any() else None


def held_state_only_at_triggers(proto, now, before, after, event, actions) -> str | None:
    """I changes only at a trigger instant, and then equals P exactly."""
    if np.array_equal(before.I, after.I) or type(event).__name__ == "Started":
        return None
    if not (type(event).__name__ == "TimerFired" and event.name == STEP and after.extra.get("fired")):
        return f"held state changed on {type(event).__name__} without a trigger"
    if not np.array_equal(after.I, after.P):
        return "held state after a trigger differs from P"
    return None


class SampleHold(Stack):
    """Sample-and-Hold with no Stage 2; sends a ``state`` message every step."""

    name: ClassVar[str] = "sample_hold"
    ETC: ClassVar[bool] = False
    SYNCHRONIZES = False
    INVARIANTS = (held_state_only_at_triggers, no_sync_belief)
    COMPONENTS = {**Stack.COMPONENTS, "trigger": TriggerParams, "belief": SampleHoldParams}

    def _init_components(self, now: float) -> None:
        t, r = self.params.trigger, self.params.belief
        self.trigger = EventTrigger(t.sigma, t.min_interval_s)
        self.rule = SampleHoldBelief(self.n_classes, r.tau, r.rho, r.hyst, r.tau_off, r.rho_off)
        self.fired = False
        self.n_i = 0.0
        self.live: tuple[int, ...] = ()

    def _sample(self, now: float) -> tuple[list[Action], tuple[bool, ...] | None]:
        """Re-arm the step, run the trigger and the belief rule; returns (actions, new b or None).

        Sets ``fired`` (this step triggered), ``n_i`` (after the sample) and ``live``.
        """
        actions: list[Action] = [SetTimer(STEP, self.params.consensus.step_s)]
        self.fired = False
        self.live = tuple(self.table.live(now))
        P = self.ewma.value
        if P is None:
            return actions, None
        known = bool(self.table.states(now))
        n_before = self.table.disagreement(now, self.trigger.held)
        self.fired = self.trigger.decide(now, P, n_before, has_neighbours=known)
        self.n_i = self.table.disagreement(now, self.trigger.held)
        return actions, self.rule.update(self.trigger.held, self.n_i)

    def _apply_b(self, b: tuple[bool, ...] | None) -> list[Action]:
        """Report a changed b, and drop s if b no longer supports it."""
        if b is None:
            return []
        return self._set_b(b) + self._clear_unsupported_s()

    def _state_message(self) -> StateMessage:
        return StateMessage(sender=self.robot_id, seq=self._next_seq(), state=f32(self.trigger.held))

    def _on_step(self, now: float) -> list[Action]:
        actions, b = self._sample(now)
        if self.trigger.held is not None and (self.fired or not self.ETC):
            actions.append(Broadcast(self._state_message()))
        return actions + self._apply_b(b)

    def _receive(self, now: float, message: Message) -> list[Action]:
        if isinstance(message, StateMessage) and len(message.state) == self.n_classes:
            self.table.offer_state(now, message.sender, message.seq, message.state)
        return []

    def _held(self) -> np.ndarray:
        held = self.trigger.held
        return np.zeros(self.n_classes) if held is None else held

    def _extra(self) -> dict[str, Any]:
        return {
            "fired": self.fired,
            "E": self.trigger.last_E,
            "n_i": self.n_i,
            "last_trigger_s": self.trigger.last_fire_s,
            "counts": tuple(self.rule.counter.counts),
            "live": self.live,
        }


class _Periodic(Stack):
    """A Stage-1 rule that shares a vector every step and forms b from the heard vectors."""

    MESSAGE: ClassVar[type[Message]]
    SYNCHRONIZES = False
    INVARIANTS = (no_sync_belief,)

    def _heard_values(self, now: float) -> list[Any]:
        """What the rule needs from the live neighbours (their last shared vectors)."""
        return list(self.table.states(now).values())

    def _on_step(self, now: float) -> list[Action]:
        actions: list[Action] = [SetTimer(STEP, self.params.consensus.step_s)]
        self.live = tuple(self.table.live(now))
        P = self.ewma.value
        if P is None:
            return actions
        b = self.rule.update(P, self._heard_values(now))
        actions.append(Broadcast(self._message()))
        return actions + self._set_b(b)

    def _receive(self, now: float, message: Message) -> list[Action]:
        if isinstance(message, self.MESSAGE):
            value = self._payload(message)
            if value is not None:
                self.table.offer_state(now, message.sender, message.seq, value)
        return []

    def _extra(self) -> dict[str, Any]:
        return {"counts": tuple(self.rule.counter.counts), "live": self.live}


class Averaging(_Periodic):
    """Iterated nearest-neighbour average consensus; sends an ``average`` message every step."""

    name: ClassVar[str] = "averaging"
    MESSAGE = AverageMessage
    COMPONENTS = {**Stack.COMPONENTS, "belief": AveragingParams}

    def _init_components(self, now: float) -> None:
        r = self.params.belief
        self.rule = AveragingBelief(self.n_classes, r.on, r.off, r.hyst)
        self.live: tuple[int, ...] = ()

    def _payload(self, message: AverageMessage):
        return message.x if len(message.x) == self.n_classes else None

    def _message(self) -> AverageMessage:
        return AverageMessage(sender=self.robot_id, seq=self._next_seq(), x=f32(self.rule.x))

    def _held(self) -> np.ndarray:
        return self.rule.x


class EntropyFusion(_Periodic):
    """Strongest choice plus entropy certainty; sends an ``entropy`` message every step."""

    name: ClassVar[str] = "entropy"
    MESSAGE = EntropyMessage
    COMPONENTS = {**Stack.COMPONENTS, "belief": EntropyParams}

    def _init_components(self, now: float) -> None:
        r = self.params.belief
        self.rule = EntropyFusionBelief(self.n_classes, r.on, r.off, r.hyst)
        self._choice = (0, 0.0)
        self.live: tuple[int, ...] = ()

    def _heard_values(self, now: float) -> list[tuple[int, float]]:
        return [(int(v[0]), float(v[1])) for v in self.table.states(now).values()]

    def _on_step(self, now: float) -> list[Action]:
        P = self.ewma.value
        if P is not None:
            self._choice = self.rule.choice(P)
        return super()._on_step(now)

    def _payload(self, message: EntropyMessage):
        if 0 <= message.choice < self.n_classes and 0.0 <= message.certainty <= 1.0:
            return (float(message.choice), float(message.certainty))
        return None

    def _message(self) -> EntropyMessage:
        choice, c = self._choice
        return EntropyMessage(sender=self.robot_id, seq=self._next_seq(), choice=choice, certainty=f32([c])[0])

    def _held(self) -> np.ndarray:
        return self.rule.support


class NeighbourVariance(_Periodic):
    """Lowest-disagreement candidate class; sends a ``prediction`` message every step."""

    name: ClassVar[str] = "variance"
    MESSAGE = PredictionMessage
    COMPONENTS = {**Stack.COMPONENTS, "belief": VarianceParams}

    def _init_components(self, now: float) -> None:
        r = self.params.belief
        self.rule = NeighbourVarianceBelief(self.n_classes, r.on, r.off, r.max_d, r.off_d, r.hyst)
        self._shared = np.zeros(self.n_classes)
        self.live: tuple[int, ...] = ()

    def _on_step(self, now: float) -> list[Action]:
        P = self.ewma.value
        if P is not None:
            self._shared = P
        return super()._on_step(now)

    def _payload(self, message: PredictionMessage):
        return message.P if len(message.P) == self.n_classes else None

    def _message(self) -> PredictionMessage:
        return PredictionMessage(sender=self.robot_id, seq=self._next_seq(), P=f32(self._shared))

    def _held(self) -> np.ndarray:
        return self._shared
