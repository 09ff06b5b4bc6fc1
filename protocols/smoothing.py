"""Temporal smoothing of classifier outputs: the EWMA P <- P + alpha (p - P).

alpha is constant, or ramps linearly from ``alpha_start`` to ``alpha_end`` over the first
``ramp_steps`` updates and then stays at ``alpha_end`` (the authors ramp 0.05 -> 0.4 over 150
predictions; their schedule restarts the ramp every 150 predictions, a sawtooth we do not copy).
P starts at zero (the authors' choice: P sums to less than 1 while it warms up) or at the first
prediction (P then stays in the simplex).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .params import check, param

INITS = ("zero", "first")


@dataclass(frozen=True)
class SmoothingParams:
    """The EWMA of classifier outputs (every built-in stack)."""

    alpha_start: float = param(0.05, "EWMA alpha at the first prediction (authors: 0.05).", gt=0, le=1)
    alpha_end: float = param(0.4, "EWMA alpha after the ramp; the constant alpha when ramp_steps is 0 (authors: 0.4).", gt=0, le=1)
    ramp_steps: int = param(150, "Predictions over which alpha ramps linearly; 0 = constant alpha_end (authors: 150).", "predictions", ge=0)
    init: str = param("zero", "EWMA start: 'zero' (authors) or 'first' (the first prediction).", choices=INITS)

    def __post_init__(self) -> None:
        check(self)


class Ewma:
    """Exponentially weighted moving average of probability vectors of length ``n_classes``.

    ``ramp_steps = 0`` means a constant ``alpha_end``. The update count is the number of predictions
    seen; it selects alpha for the next update.
    """

    @classmethod
    def from_params(cls, n_classes: int, p: SmoothingParams) -> "Ewma":
        return cls(n_classes, p.alpha_start, p.alpha_end, p.ramp_steps, p.init)

    def __init__(
        self,
        n_classes: int,
        alpha_start: float = 0.05,
        alpha_end: float = 0.4,
        ramp_steps: int = 150,
        init: str = "zero",
    ):
        if not (0.0 < alpha_start <= 1.0 and 0.0 < alpha_end <= 1.0):
            raise ValueError("EWMA alphas must lie in (0, 1]")
        if ramp_steps < 0:
            raise ValueError("ramp_steps must be >= 0")
        if init not in INITS:
            raise ValueError(f"init must be one of {INITS}, got {init!r}")
        self.n_classes = int(n_classes)
        self.alpha_start = float(alpha_start)
        self.alpha_end = float(alpha_end)
        self.ramp_steps = int(ramp_steps)
        self.init = init
        self.count = 0
        self._value: np.ndarray | None = np.zeros(self.n_classes) if init == "zero" else None

    @property
    def value(self) -> np.ndarray | None:
        """The smoothed vector P (a copy), or ``None`` before the first prediction under init 'first'."""
        return None if self._value is None else self._value.copy()

    def alpha(self) -> float:
        """The alpha the next update will use."""
        if self.ramp_steps == 0:
            return self.alpha_end
        frac = min(self.count / self.ramp_steps, 1.0)
        return self.alpha_start + (self.alpha_end - self.alpha_start) * frac

    def update(self, p: np.ndarray) -> np.ndarray:
        """Fold in one prediction ``p`` (shape (M,)) and return the new P (a copy)."""
        p = np.asarray(p, dtype=float)
        if p.shape != (self.n_classes,):
            raise ValueError(f"prediction has shape {p.shape}, expected ({self.n_classes},)")
        if self._value is None:
            self._value = p.copy()
        else:
            self._value = self._value + self.alpha() * (p - self._value)
        self.count += 1
        return self._value.copy()
