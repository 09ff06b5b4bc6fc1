"""Event-triggered sampling and transmission (send-on-delta, after Seyboth et al.).

A robot holds a sampled state I_i. At each consensus step it measures its self-disagreement
E_i = ||P_i - I_i||^2 and its disagreement with its neighbours n_i = sum_j ||I_i - I_j||^2 over the
last I_j heard from each live neighbour, and fires (I_i <- P_i, transmit) when E_i >= sigma n_i.

Edges, decided here and documented in docs/protocols.md:

* ``sigma == 0``: fire at every step (periodic sampling and transmission).
* no live neighbour (nothing to compare with): fire, so a lone robot keeps announcing itself and can
  be discovered; ``min_interval_s`` bounds the rate.
* neighbours known and n_i == 0 (exact agreement): fire only when E_i > 0. Under ``>=`` the rule would
  fire even when sampling changes nothing and the message says nothing new.
* the first step with a prediction always fires (there is no I_i yet).
* a step less than ``min_interval_s`` after the last trigger never fires.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .base import Message
from .params import check, param
from .wire import F32_BYTES, SEQ_BYTES


@dataclass(frozen=True)
class TriggerParams:
    """The event trigger (Sample-and-Hold and the stacks built on it)."""

    sigma: float = param(0.02211, "Sample and send when E_i >= sigma n_i; 0 = every step (authors: 0.02211).", ge=0)
    min_interval_s: float = param(0.0, "Minimum time between two triggers.", "s", ge=0)

    def __post_init__(self) -> None:
        check(self)


def trigger_fires(E: float, n: float, sigma: float, *, has_neighbours: bool) -> bool:
    """The trigger rule alone, without the first-sample and minimum-interval cases."""
    if sigma == 0.0 or not has_neighbours:
        return True
    if n == 0.0:
        return E > 0.0
    return E >= sigma * n


def self_disagreement(P: np.ndarray, I: np.ndarray) -> float:
    """E_i = ||P_i - I_i||^2."""
    d = np.asarray(P, dtype=float) - np.asarray(I, dtype=float)
    return float(d @ d)


class EventTrigger:
    """Holds I_i and decides, once per step, whether to sample and transmit.

    ``sigma`` is dimensionless (>= 0); ``min_interval_s`` is the minimum time between triggers, seconds.
    """

    def __init__(self, sigma: float = 0.02211, min_interval_s: float = 0.0):
        if sigma < 0:
            raise ValueError("sigma must be >= 0")
        if min_interval_s < 0:
            raise ValueError("min_interval_s must be >= 0")
        self.sigma = float(sigma)
        self.min_interval_s = float(min_interval_s)
        self.held: np.ndarray | None = None
        self.last_fire_s: float | None = None
        self.last_E = 0.0
        self.last_n = 0.0

    def decide(self, now: float, P: np.ndarray, n: float, has_neighbours: bool) -> bool:
        """Evaluate the rule at local time ``now``; on a trigger, I_i becomes a copy of ``P``."""
        self.last_n = float(n)
        if self.held is None:
            self.last_E = float("inf")
            fire = True
        else:
            self.last_E = self._distance(P, self.held)
            fire = trigger_fires(self.last_E, n, self.sigma, has_neighbours=has_neighbours)
        if fire and self.last_fire_s is not None and now - self.last_fire_s < self.min_interval_s:
            fire = False
        if fire:
            self.held = self._hold(P)
            self.last_fire_s = float(now)
        return fire

    #: E_i of ``P`` against the held state (a subclass may compute the same value another way)
    _distance = staticmethod(self_disagreement)

    def _hold(self, P: np.ndarray) -> np.ndarray:
        """The held state I_i after a trigger at ``P``: here a fresh copy."""
        return np.array(P, dtype=float, copy=True)


# --------------------------------------------------------------------------- the held-state message


@dataclass(frozen=True)
class StateMessage(Message):
    """A held state I_j, sent at trigger instants (or every step without ETC).

    Size: header + seq (u32) + M float32.
    """

    seq: int = 0
    state: tuple[float, ...] = ()
    kind: ClassVar[str] = "state"

    def size_bytes(self) -> int:
        return self.HEADER_BYTES + SEQ_BYTES + F32_BYTES * len(self.state)
