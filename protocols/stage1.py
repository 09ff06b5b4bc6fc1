"""A stack built from a Stage-1 component, and the Stage-1-only stacks (Stage 1 + no Stage 2).

``BeliefStack`` holds one Stage-1 component (``belief.stage.Stage1``: Sample-and-Hold, averaging,
entropy fusion or neighbour variance) as ``self.stage1`` and runs it at every consensus step; a
Stage 2 (PureSH, ESB, ESI in ``stacks``, or a stack of your own) adds its part through the public
hooks below, without touching the Stage-1 internals. With no Stage 2 (``SampleHold``, ``Averaging``,
``EntropyFusion``, ``NeighbourVariance``) s_i stays empty.

Public hooks (stable names; docs/protocols.md, "Extension points"):

* class attributes ``STAGE1`` (the component class), ``ETC`` (share only at trigger instants),
  ``PIGGYBACK`` (Stage 2 carries the Stage-1 value in its own messages), ``SYNC_COMPONENTS`` and
  ``SYNC_INVARIANTS`` (Stage 2's parameter components and invariants). ``COMPONENTS`` and
  ``INVARIANTS`` follow from them (Stage 1's first) unless a class sets them itself.
* ``make_stage1()``: build the component (at construction and every Started).
* ``on_belief(now, b)``: what a new internal belief from Stage 1 does (default: set b, drop s when b
  no longer supports it).
* ``sync_step(now, step)``: Stage 2's part of the consensus step, after Stage 1 and ``on_belief``.
* ``sync_receive(now, message)``: Stage 2's handling of a message Stage 1 did not take.
* with the ``Stack`` API: ``_timers``/``_handlers`` (Stage 2's timers), ``_set_b``/``_set_s``,
  ``_next_seq``, ``_extra``/``_anomaly``, ``table``, ``ewma``, ``params``.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from .base import Action, Broadcast, Message, SetTimer
from .belief.averaging import AveragingStage1
from .belief.entropy import EntropyStage1
from .belief.sample_hold import SampleHoldStage1, held_state_only_at_triggers
from .belief.stage import Stage1, Stage1Step
from .belief.variance import VarianceStage1
from .stack import STEP, Stack
from .trigger import EventTrigger


def no_sync_belief(proto, now, before, after, event, actions) -> str | None:
    """Stage-1 stacks never set s."""
    return "a Stage-1 stack set its synchronized belief" if after.s.any() else None


class BeliefStack(Stack):
    """A stack whose internal belief comes from a Stage-1 component (``STAGE1``), with no Stage 2 of
    its own: subclasses add one through ``on_belief``, ``sync_step``, ``sync_receive`` and timers.

    A consensus step re-arms the step timer, runs ``stage1.on_step``, broadcasts the Stage-1 message
    when the step shares (unless ``PIGGYBACK``), then calls ``on_belief`` and ``sync_step``; the
    actions come out in that order.
    """

    name: ClassVar[str] = "belief_stack"
    STAGE1: ClassVar[type[Stage1]] = SampleHoldStage1
    ETC: ClassVar[bool] = False
    PIGGYBACK: ClassVar[bool] = False
    SYNCHRONIZES = False
    SYNC_COMPONENTS: ClassVar[dict[str, type]] = {}
    SYNC_INVARIANTS: ClassVar[tuple] = (no_sync_belief,)
    COMPONENTS = {**Stack.COMPONENTS, **SampleHoldStage1.COMPONENTS}
    INVARIANTS = (held_state_only_at_triggers, no_sync_belief)

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "COMPONENTS" not in cls.__dict__:
            cls.COMPONENTS = {**Stack.COMPONENTS, **cls.STAGE1.COMPONENTS, **cls.SYNC_COMPONENTS}
        if "INVARIANTS" not in cls.__dict__:
            cls.INVARIANTS = (*cls.STAGE1.INVARIANTS, *cls.SYNC_INVARIANTS)

    # ----------------------------------------------------------------- hooks

    def make_stage1(self) -> Stage1:
        """The Stage-1 component (called at construction and at every Started, after the table)."""
        return self.STAGE1(self.n_classes, self.params, self.table, etc=self.ETC)

    def on_belief(self, now: float, b: tuple[bool, ...] | None) -> list[Action]:
        """Apply the internal belief Stage 1 formed this step (None: no prediction yet)."""
        if b is None:
            return []
        return self._set_b(b) + self._clear_unsupported_s()

    def sync_step(self, now: float, step: Stage1Step) -> list[Action]:
        """Stage 2's part of a consensus step (none here)."""
        return []

    def sync_receive(self, now: float, message: Message) -> list[Action]:
        """Stage 2's handling of a message from another robot that Stage 1 did not take (none here)."""
        return []

    # ----------------------------------------------------------------- Stack API

    def _init_components(self, now: float) -> None:
        self.stage1 = self.make_stage1()

    def _on_step(self, now: float) -> list[Action]:
        actions: list[Action] = [SetTimer(STEP, self.params.consensus.step_s)]
        step = self.stage1.on_step(now, self.ewma.value)
        if step.share and not self.PIGGYBACK:
            actions.append(Broadcast(self.stage1.message(self.robot_id, self._next_seq())))
        actions += self.on_belief(now, step.b)
        return actions + self.sync_step(now, step)

    def _receive(self, now: float, message: Message) -> list[Action]:
        if not self.PIGGYBACK and self.stage1.on_message(now, message):
            return []
        return self.sync_receive(now, message)

    def _held(self) -> np.ndarray:
        return self.stage1.held()

    def _extra(self) -> dict[str, Any]:
        return self.stage1.extra()

    # ----------------------------------------------------------------- Stage-1 state, read-only

    @property
    def rule(self) -> Any:
        """The Stage-1 belief rule (``rule.counter``: its hysteresis counter)."""
        return self.stage1.rule

    @property
    def trigger(self) -> EventTrigger | None:
        """The Stage-1 event trigger, or None for a rule without one."""
        return getattr(self.stage1, "trigger", None)

    @property
    def fired(self) -> bool:
        """Whether the last step's Stage-1 value was new (its trigger fired)."""
        return self.stage1.fired

    @property
    def live(self) -> tuple[int, ...]:
        """Live neighbour ids at the last consensus step."""
        return self.stage1.live


class SampleHold(BeliefStack):
    """Sample-and-Hold with no Stage 2; sends a ``state`` message every step."""

    name: ClassVar[str] = "sample_hold"
    STAGE1 = SampleHoldStage1


class Averaging(BeliefStack):
    """Iterated nearest-neighbour average consensus; sends an ``average`` message every step."""

    name: ClassVar[str] = "averaging"
    STAGE1 = AveragingStage1


class EntropyFusion(BeliefStack):
    """Strongest choice plus entropy certainty; sends an ``entropy`` message every step."""

    name: ClassVar[str] = "entropy"
    STAGE1 = EntropyStage1


class NeighbourVariance(BeliefStack):
    """Lowest-disagreement candidate class; sends a ``prediction`` message every step."""

    name: ClassVar[str] = "variance"
    STAGE1 = VarianceStage1
