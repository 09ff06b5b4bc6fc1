"""ESB's Stage 2 over entropy fusion: the built-in stacks' extension points in one worked composition.

``EntropyESB`` keeps everything of ESB after the internal belief (Boolean gossip with its epoch
rolls, merge announcements and quiet-period conclusion, the anomaly counter) and replaces its
Stage 1 (event trigger + Sample-and-Hold) with entropy fusion: every step a robot shares its
strongest class and its certainty, and believes the class the certainty-weighted vote of itself and
its live neighbours supports. Setting ``STAGE1`` is all it takes; the stack's components follow
(consensus, smoothing, belief = entropy fusion's, gossip, anomaly: no ``trigger``), and so do its
invariants (ESB's Stage-2 ones; Sample-and-Hold's "held state only at triggers" no longer applies).

It adds one invariant of its own through ``SYNC_INVARIANTS`` and one hook override:
``on_belief`` reports, in the view, the step at which the internal belief last changed
(``belief_changed_s``), to show where a Stage 2 sees what Stage 1 decided.

Messages: ``entropy`` every step (header + seq u32 + class u8 + certainty f32 = 13 bytes) and ESB's
``gossip``. Timers: ``step``, ``gossip.roll``, ``gossip.merge``, ``gossip.quiet``.
Scenario: scenarios/examples/esb-entropy.yaml; check it with
``syncsbc check syncsbc.protocols.examples.esb_entropy:EntropyESB``.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from syncsbc.protocols.base import Action, Broadcast, InternalBeliefChanged
from syncsbc.protocols.belief.entropy import EntropyMessage, EntropyStage1, certainty
from syncsbc.protocols.stacks import ESB
from syncsbc.protocols.wire import f32


def shares_its_strongest_choice(proto, now, before, after, event, actions) -> str | None:
    """Every ``entropy`` message the robot sends names argmax P and the certainty of P (float32)."""
    for action in actions:
        if isinstance(action, Broadcast) and isinstance(action.message, EntropyMessage):
            m = action.message
            want = (int(np.argmax(after.P)), f32([certainty(after.P)])[0])
            if (m.choice, m.certainty) != want:
                return f"sent choice {m.choice} certainty {m.certainty:.4g}; P {np.round(after.P, 4).tolist()} gives {want}"
    return None


class EntropyESB(ESB):
    """ESB's Boolean gossip and anomaly counter over entropy-fusion Stage 1."""

    name: ClassVar[str] = "esb_entropy"
    STAGE1 = EntropyStage1
    SYNC_INVARIANTS = (*ESB.SYNC_INVARIANTS, shares_its_strongest_choice)

    def _init_components(self, now: float) -> None:
        super()._init_components(now)
        self.belief_changed_s: float | None = None

    def on_belief(self, now: float, b: tuple[bool, ...] | None) -> list[Action]:
        actions = super().on_belief(now, b)
        if any(isinstance(a, InternalBeliefChanged) for a in actions):
            self.belief_changed_s = now
        return actions

    def _extra(self) -> dict[str, Any]:
        extra = super()._extra()
        extra["belief_changed_s"] = self.belief_changed_s
        return extra
