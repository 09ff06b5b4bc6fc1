"""Averaging: iterated nearest-neighbour average consensus over received values (after Olfati-Saber).

Each robot keeps a consensus vector x_i, broadcast every step. At a step it becomes the mean of its
own current prediction and the last x_j heard from each live neighbour:

    x_i <- (P_i + sum_j x_j) / (1 + |N_i|)

Iterating spreads information over many hops while the own term keeps x_i tracking new predictions
(plain x_i <- mean(x_i, x_j) would converge to a fixed average and ignore everything learnt later).
x_i stays in the simplex when the P_i do. The belief is the counter rule on w = argmax x_i:
qualifying when x_w >= on, failing when x_w < off (probabilities).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Iterable

import numpy as np

from ..base import Message
from ..params import check, param
from ..wire import F32_BYTES, SEQ_BYTES, f32
from .hysteresis import HysteresisCounter
from .sample_hold import HYST_DOC
from .stage import PeriodicStage1


@dataclass(frozen=True)
class AveragingParams:
    """The Averaging belief rule."""

    on: float = param(0.6, "Consensus value to count up.", "probability")
    off: float = param(0.4, "Consensus value below which to count down.", "probability")
    hyst: int = param(5, HYST_DOC, "steps", ge=1)

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class AverageMessage(Message):
    """A consensus vector x_j. Size: header + seq (u32) + M float32."""

    seq: int = 0
    x: tuple[float, ...] = ()
    kind: ClassVar[str] = "average"

    def size_bytes(self) -> int:
        return self.HEADER_BYTES + SEQ_BYTES + F32_BYTES * len(self.x)


def average_step(P: np.ndarray, heard: Iterable[np.ndarray]) -> np.ndarray:
    """(P + sum of heard x_j) / (1 + number heard)."""
    total = np.array(P, dtype=float, copy=True)
    count = 1
    for x in heard:
        total += x
        count += 1
    return total / count


class AveragingBelief:
    """The consensus vector and the counter rule on it."""

    def __init__(self, n_classes: int, on: float = 0.6, off: float = 0.4, hyst: int = 5):
        self.on, self.off = float(on), float(off)
        self.x = np.zeros(int(n_classes))
        self.counter = HysteresisCounter(n_classes, hyst)

    def update(self, P: np.ndarray, heard: Iterable[np.ndarray]) -> tuple[bool, ...]:
        self.x = average_step(P, heard)
        w = int(np.argmax(self.x))
        qualifies = bool(self.x[w] >= self.on)
        return self.counter.step(w, qualifies, (not qualifies) and bool(self.x[w] < self.off))


class AveragingStage1(PeriodicStage1):
    """Stage 1 by averaging: shares x_i in an ``average`` message every step; I shows x_i."""

    name: ClassVar[str] = "averaging"
    COMPONENTS: ClassVar[dict[str, type]] = {"belief": AveragingParams}
    MESSAGE = AverageMessage

    def __init__(self, n_classes, params, table, *, etc=False):
        super().__init__(n_classes, params, table, etc=etc)
        r = params.belief
        self.rule = AveragingBelief(self.n_classes, r.on, r.off, r.hyst)

    def shared(self) -> tuple[float, ...]:
        return f32(self.rule.x)

    def message(self, sender: int, seq: int) -> AverageMessage:
        return AverageMessage(sender=sender, seq=seq, x=self.shared())

    def _values(self, message: AverageMessage):
        return message.x

    def _accept(self, values):
        return values if len(values) == self.n_classes else None

    def held(self) -> np.ndarray:
        return self.rule.x
