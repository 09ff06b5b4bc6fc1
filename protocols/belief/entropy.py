"""Entropy-based fusion (after Zheng et al. 2023): share the strongest choice and a certainty.

Each robot broadcasts, every step, its choice k_i = argmax P_i and its certainty
c_i = 1 - H(P_i / sum P_i) / log M in [0, 1] (1 for a one-hot P, 0 for a uniform one). The support of
class k is the certainty-weighted vote over the robot and its live neighbours,

    support_k = (c_i [k_i = k] + sum_j c_j [k_j = k]) / (1 + |N_i|)  in [0, 1],

and the belief is the counter rule on w = argmax support: qualifying when support_w >= on, failing
when support_w < off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Iterable

import numpy as np

from ..base import Message
from ..params import check, param
from ..wire import CLASS_BYTES, F32_BYTES, SEQ_BYTES, f32
from .hysteresis import HysteresisCounter
from .sample_hold import HYST_DOC
from .stage import PeriodicStage1


@dataclass(frozen=True)
class EntropyParams:
    """The entropy-fusion belief rule."""

    on: float = param(0.5, "Certainty-weighted support to count up, in [0, 1].")
    off: float = param(0.3, "Support below which to count down, in [0, 1].")
    hyst: int = param(5, HYST_DOC, "steps", ge=1)

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class EntropyMessage(Message):
    """A choice and its certainty. Size: header + seq (u32) + class (u8) + float32."""

    seq: int = 0
    choice: int = 0
    certainty: float = 0.0
    kind: ClassVar[str] = "entropy"

    def size_bytes(self) -> int:
        return self.HEADER_BYTES + SEQ_BYTES + CLASS_BYTES + F32_BYTES


def certainty(P: np.ndarray) -> float:
    """1 - normalised Shannon entropy of P (0 for an all-zero P)."""
    P = np.asarray(P, dtype=float)
    total = float(P.sum())
    if total <= 0 or len(P) < 2:
        return 0.0
    q = np.clip(P / total, 0.0, 1.0)
    nz = q[q > 0]
    h = float(-(nz * np.log(nz)).sum())
    return float(min(1.0, max(0.0, 1.0 - h / math.log(len(P)))))


def support(n_classes: int, own: tuple[int, float], heard: Iterable[tuple[int, float]]) -> np.ndarray:
    """Certainty-weighted votes per class over self and neighbours, divided by the number of voters."""
    votes = np.zeros(n_classes)
    count = 0
    for choice, c in [own, *heard]:
        votes[choice] += c
        count += 1
    return votes / count


class EntropyFusionBelief:
    """Fused support and the counter rule on it."""

    def __init__(self, n_classes: int, on: float = 0.5, off: float = 0.3, hyst: int = 5):
        self.n_classes = int(n_classes)
        self.on, self.off = float(on), float(off)
        self.support = np.zeros(self.n_classes)
        self.counter = HysteresisCounter(n_classes, hyst)

    @staticmethod
    def choice(P: np.ndarray) -> tuple[int, float]:
        """(k_i, c_i) this robot shares."""
        return int(np.argmax(P)), certainty(P)

    def update(self, P: np.ndarray, heard: Iterable[tuple[int, float]]) -> tuple[bool, ...]:
        self.support = support(self.n_classes, self.choice(P), heard)
        w = int(np.argmax(self.support))
        qualifies = bool(self.support[w] >= self.on)
        return self.counter.step(w, qualifies, (not qualifies) and bool(self.support[w] < self.off))


class EntropyStage1(PeriodicStage1):
    """Stage 1 by entropy fusion: shares (k_i, c_i) in an ``entropy`` message every step; I shows the
    support. Shared as two wire values, (k_i, c_i), when carried inside another message."""

    name: ClassVar[str] = "entropy"
    COMPONENTS: ClassVar[dict[str, type]] = {"belief": EntropyParams}
    MESSAGE = EntropyMessage

    def __init__(self, n_classes, params, table, *, etc=False):
        super().__init__(n_classes, params, table, etc=etc)
        r = params.belief
        self.rule = EntropyFusionBelief(self.n_classes, r.on, r.off, r.hyst)
        self._choice = (0, 0.0)

    def _remember(self, P: np.ndarray) -> None:
        self._choice = self.rule.choice(P)

    def _heard(self, now: float) -> list[tuple[int, float]]:
        return [(int(v[0]), float(v[1])) for v in self.table.states(now).values()]

    def shared(self) -> tuple[float, ...]:
        choice, c = self._choice
        return (float(choice), f32([c])[0])

    def message(self, sender: int, seq: int) -> EntropyMessage:
        choice, c = self._choice
        return EntropyMessage(sender=sender, seq=seq, choice=choice, certainty=f32([c])[0])

    def _values(self, message: EntropyMessage):
        return (message.choice, message.certainty)

    def _accept(self, values):
        if len(values) != 2:
            return None
        choice, c = values
        if 0 <= choice < self.n_classes and float(choice).is_integer() and 0.0 <= c <= 1.0:
            return (float(choice), float(c))
        return None

    def held(self) -> np.ndarray:
        return self.rule.support
