"""Sample-and-Hold internal belief (the authors' tuned rule) on the held state I_i.

w = argmax I_i. The step qualifies w when I_w >= tau and n_i <= rho (the robot holds a confident
sample and agrees with its neighbours), fails it when I_w < tau_off or n_i > rho_off, and otherwise
keeps the counts. b_k = count_k >= hyst (see ``hysteresis``). tau, tau_off are probabilities;
rho, rho_off are in units of squared probability distance summed over neighbours.

``SampleHoldStage1`` is the Stage-1 component built on it: the event trigger samples P_i into I_i,
then the counter rule runs on (I_i, n_i); it shares I_i in a ``state`` message.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..params import check, param
from ..stack import STEP
from ..trigger import EventTrigger, StateMessage, TriggerParams
from ..wire import f32
from .hysteresis import HysteresisCounter
from .stage import Stage1, Stage1Step

HYST_DOC = "Qualifying steps before a class turns on (authors: 5)."


@dataclass(frozen=True)
class SampleHoldParams:
    """The Sample-and-Hold belief rule (sample_hold, pure_sh, esb, esi)."""

    tau: float = param(0.616, "Max I_i must reach this to count up (authors: 0.616).", "probability")
    rho: float = param(5.76, "n_i must be at most this to count up (authors: 5.76).", "squared probability", ge=0)
    hyst: int = param(5, HYST_DOC, "steps", ge=1)
    tau_off: float = param(0.3, "Max I_i below this counts down (authors: 0.3).", "probability")
    rho_off: float = param(10.0, "n_i above this counts down (authors: 10).", "squared probability", ge=0)

    def __post_init__(self) -> None:
        check(self)


def verdict(I: np.ndarray, n_i: float, tau: float, rho: float, tau_off: float, rho_off: float) -> tuple[int, bool, bool]:
    """(w, qualifies, fails) for one step."""
    w = int(np.argmax(I))
    qualifies = bool(I[w] >= tau and n_i <= rho)
    fails = (not qualifies) and bool(I[w] < tau_off or n_i > rho_off)
    return w, qualifies, fails


class SampleHoldBelief:
    """The counter rule applied to (I_i, n_i) once per step."""

    def __init__(
        self,
        n_classes: int,
        tau: float = 0.616,
        rho: float = 5.76,
        hyst: int = 5,
        tau_off: float = 0.3,
        rho_off: float = 10.0,
    ):
        self.tau, self.rho, self.tau_off, self.rho_off = float(tau), float(rho), float(tau_off), float(rho_off)
        self.counter = HysteresisCounter(n_classes, hyst)

    def update(self, I: np.ndarray, n_i: float) -> tuple[bool, ...]:
        w, q, f = verdict(np.asarray(I, dtype=float), n_i, self.tau, self.rho, self.tau_off, self.rho_off)
        return self.counter.step(w, q, f)


def held_state_only_at_triggers(proto, now, before, after, event, actions) -> str | None:
    """I changes only at a trigger instant, and then equals P exactly."""
    if np.array_equal(before.I, after.I) or type(event).__name__ == "Started":
        return None
    if not (type(event).__name__ == "TimerFired" and event.name == STEP and after.extra.get("fired")):
        return f"held state changed on {type(event).__name__} without a trigger"
    if not np.array_equal(after.I, after.P):
        return "held state after a trigger differs from P"
    return None


class SampleHoldStage1(Stage1):
    """Stage 1 by Sample-and-Hold: the event trigger (``trigger``) holds I_i, the counter rule forms b.

    Shares I_i in a ``state`` message every step (``etc=False``) or only at trigger instants
    (``etc=True``), and never before the first sample. Its view adds ``fired``, ``E`` (E_i of the
    last step), ``n_i`` (after the sample) and ``last_trigger_s`` (local s, None before the first).
    """

    name: ClassVar[str] = "sample_hold"
    COMPONENTS: ClassVar[dict[str, type]] = {"trigger": TriggerParams, "belief": SampleHoldParams}
    MESSAGE = StateMessage
    INVARIANTS: ClassVar[tuple] = (held_state_only_at_triggers,)

    def __init__(self, n_classes, params, table, *, etc=False):
        super().__init__(n_classes, params, table, etc=etc)
        t, r = params.trigger, params.belief
        self.trigger = EventTrigger(t.sigma, t.min_interval_s)
        self.rule = SampleHoldBelief(self.n_classes, r.tau, r.rho, r.hyst, r.tau_off, r.rho_off)
        self.n_i = 0.0

    def on_step(self, now: float, P: np.ndarray | None) -> Stage1Step:
        """Measure n_i, let the trigger decide (I_i <- P_i when it fires), then apply the counter rule."""
        self.fired = False
        self.live = tuple(self.table.live(now))
        b = None
        if P is not None:
            known = bool(self.table.states(now))
            n_before = self.table.disagreement(now, self.trigger.held)
            self.fired = self.trigger.decide(now, P, n_before, has_neighbours=known)
            self.n_i = self.table.disagreement(now, self.trigger.held)
            b = self.rule.update(self.trigger.held, self.n_i)
        return Stage1Step(self.trigger.held is not None and (self.fired or not self.etc), b)

    def shared(self) -> tuple[float, ...]:
        held = self.trigger.held
        return () if held is None else f32(held)

    def message(self, sender: int, seq: int) -> StateMessage:
        return StateMessage(sender=sender, seq=seq, state=self.shared())

    def _values(self, message: StateMessage):
        return message.state

    def _accept(self, values):
        return values if len(values) == self.n_classes else None

    def held(self) -> np.ndarray:
        held = self.trigger.held
        return np.zeros(self.n_classes) if held is None else held

    def extra(self) -> dict[str, Any]:
        return {
            "fired": self.fired,
            "E": self.trigger.last_E,
            "n_i": self.n_i,
            "last_trigger_s": self.trigger.last_fire_s,
            "counts": tuple(self.rule.counter.counts),
            "live": self.live,
        }
