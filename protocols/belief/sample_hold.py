"""Sample-and-Hold internal belief (the authors' tuned rule) on the held state I_i.

w = argmax I_i. The step qualifies w when I_w >= tau and n_i <= rho (the robot holds a confident
sample and agrees with its neighbours), fails it when I_w < tau_off or n_i > rho_off, and otherwise
keeps the counts. b_k = count_k >= hyst (see ``hysteresis``). tau, tau_off are probabilities;
rho, rho_off are in units of squared probability distance summed over neighbours.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import check, param
from .hysteresis import HysteresisCounter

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
