"""Sample-and-Hold internal belief (the authors' tuned rule) on the held state I_i.

w = argmax I_i. The step qualifies w when I_w >= tau and n_i <= rho (the robot holds a confident
sample and agrees with its neighbours), fails it when I_w < tau_off or n_i > rho_off, and otherwise
keeps the counts. b_k = count_k >= hyst (see ``hysteresis``). tau, tau_off are probabilities;
rho, rho_off are in units of squared probability distance summed over neighbours.
"""

from __future__ import annotations

import numpy as np

from .hysteresis import HysteresisCounter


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
