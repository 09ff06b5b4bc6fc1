"""Anomaly likelihood: a robot's running count of disagreements with its swarm, squashed to [0, 1].

The counter rises by ``up`` for each disagreement and falls by ``down`` for each agreement, floored
at 0; the likelihood is c / (c + half), 0.5 when the count reaches ``half``. What counts as a
disagreement is the stack's business: for ESB, a class a neighbour's gossip asserts that the robot's
own belief rejects (and an agreement, a class both assert), counted once per neighbour and epoch;
for ESI, a step at which the robot does not hold the belief of the largest membership set.
"""

from __future__ import annotations

from dataclasses import dataclass

from .params import check, param


@dataclass(frozen=True)
class AnomalyParams:
    """The anomaly counter (ESB, ESI)."""

    up: float = param(2.0, "Counter increment per disagreement (authors: 2).", ge=0)
    down: float = param(1.0, "Counter decrement per agreement (authors: 1).", ge=0)
    half: float = param(10.0, "Count at which the likelihood is 0.5.", gt=0)

    def __post_init__(self) -> None:
        check(self)


class AnomalyCounter:
    """``up``, ``down``: counter increments (>= 0); ``half``: count at likelihood 0.5 (> 0)."""

    def __init__(self, up: float = 2.0, down: float = 1.0, half: float = 10.0):
        if up < 0 or down < 0 or half <= 0:
            raise ValueError("anomaly up/down must be >= 0 and half > 0")
        self.up, self.down, self.half = float(up), float(down), float(half)
        self.count = 0.0

    def observe(self, disagreements: int = 0, agreements: int = 0) -> None:
        self.count = max(0.0, self.count + self.up * disagreements - self.down * agreements)

    @property
    def likelihood(self) -> float:
        return self.count / (self.count + self.half)
