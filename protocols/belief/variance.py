"""Neighbor Variance: choose the class with the lowest disagreement with the neighbours.

Each robot broadcasts its P_i every step. For class k the disagreement is

    d_k = sum_j (P_ik - P_jk)^2   over live neighbours j   (squared probability),

and, as the paper states, the robot selects the class with the lowest d_k. Taken over all classes
that rule picks a class nobody believes in (a class every robot gives probability ~0 has d_k ~ 0),
so the selection runs over the *candidates* {k : P_ik >= on}; with no candidate, w = argmax P_i and
the step cannot qualify. The step qualifies w when it is a candidate with d_w <= max_d, and fails it
when P_iw < off or d_w > off_d; the belief is the counter rule.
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
class VarianceParams:
    """The neighbor-variance belief rule."""

    on: float = param(0.5, "Own P to be a candidate class.", "probability")
    off: float = param(0.3, "Own P below which to count down.", "probability")
    max_d: float = param(0.2, "Disagreement at most this to count up.", "squared probability", ge=0)
    off_d: float = param(0.5, "Disagreement above this counts down.", "squared probability", ge=0)
    hyst: int = param(5, HYST_DOC, "steps", ge=1)

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class PredictionMessage(Message):
    """A smoothed prediction P_j. Size: header + seq (u32) + M float32."""

    seq: int = 0
    P: tuple[float, ...] = ()
    kind: ClassVar[str] = "prediction"

    def size_bytes(self) -> int:
        return self.HEADER_BYTES + SEQ_BYTES + F32_BYTES * len(self.P)


def disagreement(P: np.ndarray, heard: Iterable[np.ndarray]) -> np.ndarray:
    """d_k = sum_j (P_k - P_jk)^2 for every class k."""
    P = np.asarray(P, dtype=float)
    d = np.zeros_like(P)
    for Pj in heard:
        d += (P - Pj) ** 2
    return d


def select(P: np.ndarray, d: np.ndarray, on: float) -> tuple[int, bool]:
    """(w, is_candidate): the lowest-disagreement candidate, ties to the larger P then lower index."""
    candidates = [k for k in range(len(P)) if P[k] >= on]
    if not candidates:
        return int(np.argmax(P)), False
    return min(candidates, key=lambda k: (d[k], -P[k], k)), True


class NeighbourVarianceBelief:
    """Disagreement per class and the counter rule on the selected class."""

    def __init__(
        self, n_classes: int, on: float = 0.5, off: float = 0.3, max_d: float = 0.2, off_d: float = 0.5, hyst: int = 5
    ):
        self.on, self.off, self.max_d, self.off_d = float(on), float(off), float(max_d), float(off_d)
        self.d = np.zeros(int(n_classes))
        self.counter = HysteresisCounter(n_classes, hyst)

    def update(self, P: np.ndarray, heard: Iterable[np.ndarray]) -> tuple[bool, ...]:
        P = np.asarray(P, dtype=float)
        self.d = disagreement(P, heard)
        w, candidate = select(P, self.d, self.on)
        qualifies = candidate and bool(self.d[w] <= self.max_d)
        fails = (not qualifies) and bool(P[w] < self.off or self.d[w] > self.off_d)
        return self.counter.step(w, qualifies, fails)


class VarianceStage1(PeriodicStage1):
    """Stage 1 by neighbour variance: shares P_i in a ``prediction`` message every step; I shows P_i."""

    name: ClassVar[str] = "variance"
    COMPONENTS: ClassVar[dict[str, type]] = {"belief": VarianceParams}
    MESSAGE = PredictionMessage

    def __init__(self, n_classes, params, table, *, etc=False):
        super().__init__(n_classes, params, table, etc=etc)
        r = params.belief
        self.rule = NeighbourVarianceBelief(self.n_classes, r.on, r.off, r.max_d, r.off_d, r.hyst)
        self._shared = np.zeros(self.n_classes)

    def _remember(self, P: np.ndarray) -> None:
        self._shared = P

    def shared(self) -> tuple[float, ...]:
        return f32(self._shared)

    def message(self, sender: int, seq: int) -> PredictionMessage:
        return PredictionMessage(sender=sender, seq=seq, P=self.shared())

    def _values(self, message: PredictionMessage):
        return message.P

    def _accept(self, values):
        return values if len(values) == self.n_classes else None

    def held(self) -> np.ndarray:
        return self._shared
