"""The authors' EWMA (agent_classifier/predictor.py, ``process_prediction``) and the stack base that uses it.

P <- P + alpha (p - P), P starting at 0. alpha is taken from ``linspace(alpha_start, alpha_end,
ramp_steps + 1)`` by a step counter: the k-th prediction (k = 0, 1, ...) uses entry k while k <
ramp_steps; at k = ramp_steps the counter is reset, so that prediction reuses the last entry taken
(index ramp_steps - 1) and the next ones restart from index 1. alpha is a sawtooth of period
``ramp_steps`` predictions that never reaches ``alpha_end`` (authors: 0.05 -> 0.398 over 150
predictions, about 205 s at one prediction per 30 samples of a 22 Hz sensor, then 0.052 again).
Our ``protocols.smoothing.Ewma`` ramps once and then holds alpha_end.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..params import check, param
from ..smoothing import Ewma
from ..stack import ConsensusParams, Stack


@dataclass(frozen=True)
class AuthorsSmoothingParams:
    """The authors' EWMA of classifier outputs: a ramp of alpha that restarts every ramp_steps predictions."""

    alpha_start: float = param(0.05, "EWMA alpha at the first prediction of each ramp (authors: 0.05).", gt=0, le=1)
    alpha_end: float = param(0.4, "End of the linspace alpha is taken from; never reached (authors: 0.4).", gt=0, le=1)
    ramp_steps: int = param(150, "Predictions per ramp; the ramp then restarts (authors: 150).", "predictions", ge=1)
    init: str = param("zero", "EWMA start: the authors start P at zero.", choices=("zero",))

    def __post_init__(self) -> None:
        check(self)


def alpha_index(k: int, ramp_steps: int) -> int:
    """Index into ``linspace(alpha_start, alpha_end, ramp_steps + 1)`` of the alpha the k-th prediction uses
    (k counts from 0): k below ramp_steps, then ramp_steps - 1 at each restart and 1, 2, ... after it."""
    if k < ramp_steps:
        return k
    j = (k - ramp_steps) % ramp_steps
    return ramp_steps - 1 if j == 0 else j


class SawtoothEwma(Ewma):
    """``Ewma`` with the authors' restarting alpha schedule (see the module doc)."""

    @classmethod
    def from_params(cls, n_classes: int, p: AuthorsSmoothingParams) -> "SawtoothEwma":
        return cls(n_classes, p.alpha_start, p.alpha_end, p.ramp_steps, p.init)

    def __init__(self, n_classes: int, alpha_start: float = 0.05, alpha_end: float = 0.4, ramp_steps: int = 150,
                 init: str = "zero"):
        if ramp_steps < 1:
            raise ValueError("ramp_steps must be >= 1")
        super().__init__(n_classes, alpha_start, alpha_end, ramp_steps, init)
        self._alphas = np.linspace(self.alpha_start, self.alpha_end, self.ramp_steps + 1)

    def alpha(self) -> float:
        """The alpha the next update will use."""
        return float(self._alphas[alpha_index(self.count, self.ramp_steps)])


class AuthorsStack(Stack):
    """A built-in stack smoothing with the authors' EWMA: ``Stack`` with ``smoothing`` read as
    ``AuthorsSmoothingParams`` and P the ``SawtoothEwma`` of the predictions."""

    name: ClassVar[str] = "authors:stack"
    COMPONENTS: ClassVar[dict[str, type]] = {"consensus": ConsensusParams, "smoothing": AuthorsSmoothingParams}

    def _reset(self, now: float) -> None:
        super()._reset(now)
        self.ewma = SawtoothEwma.from_params(self.n_classes, self.params.smoothing)
