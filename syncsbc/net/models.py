"""Latency and loss models: when a copy arrives, and whether it is lost on the way.

Built from the ``network.latency`` and ``network.loss`` sections with ``latency_model`` and
``loss_model``. Every draw comes from a named seeded stream: ``net.latency`` for delays, ``net.loss``
for loss decisions, ``net.link`` (indexed by sender and receiver) for per-link base delays.
"""

from __future__ import annotations

import math
from typing import Callable, Sequence

import numpy as np

from ..core.rng import RandomStreams
from ..scenario.network import (
    BernoulliLoss,
    ConstantLatency,
    ExponentialLatency,
    GilbertElliottLoss,
    LogDistanceLoss,
    LogisticLoss,
    LognormalLatency,
    PerLinkLatency,
    UniformLatency,
)
from .draws import Draws

# --------------------------------------------------------------------------- latency


class Latency:
    """A delay model. ``delay(sender, receiver)`` is one draw, seconds; ``per_copy``: draw per receiver.
    ``draw``: a zero-argument ``delay`` for models that do not depend on the link (None for those that do)."""

    per_copy: bool = False
    draw: Callable[[], float] | None = None

    def __init__(self, support_s: tuple[float, float]):
        self.support_s = support_s  #: smallest and largest possible delay, seconds

    def delay(self, sender: int, receiver: int) -> float:
        raise NotImplementedError

    def delays(self, sender: int, receivers: list[int]) -> list[float]:
        """One draw per receiver, in order (the same numbers as calling ``delay`` for each), seconds."""
        return [self.delay(sender, j) for j in receivers]


class FixedLatency(Latency):
    def __init__(self, delay_s: float, per_copy: bool):
        super().__init__((delay_s, delay_s))
        self._delay = d = float(delay_s)
        self.per_copy = per_copy
        self.draw = lambda: d

    def delay(self, sender: int, receiver: int) -> float:
        return self._delay

    def delays(self, sender: int, receivers: list[int]) -> list[float]:
        return [self._delay] * len(receivers)


class DrawnLatency(Latency):
    """Delays drawn i.i.d. from a vectorised sampler (uniform, min + exponential, min + lognormal)."""

    def __init__(self, draws: Draws, support_s: tuple[float, float], per_copy: bool):
        super().__init__(support_s)
        self._next = self.draw = draws.next
        self._take = draws.take
        self.per_copy = per_copy

    def delay(self, sender: int, receiver: int) -> float:
        return self._next()

    def delays(self, sender: int, receivers: list[int]) -> list[float]:
        return self._take(len(receivers))


class LinkLatency(Latency):
    """A fixed seeded base per directed link (uniform on [low, high]) plus exponential jitter per copy."""

    per_copy = True

    def __init__(self, cfg: PerLinkLatency, streams: RandomStreams):
        super().__init__(cfg.support_s())
        self._low, self._span = cfg.base_low_s, cfg.base_high_s - cfg.base_low_s
        self._streams = streams
        self._base: dict[tuple[int, int], float] = {}
        mean = cfg.jitter_mean_s
        self._jitter = Draws(streams.generator("net.latency"), lambda rng, n: rng.exponential(mean, n)).next if mean > 0 else None

    def base_s(self, sender: int, receiver: int) -> float:
        """The link's base delay, seconds: the same for a given seed whatever else happens in the run."""
        key = (sender, receiver)
        base = self._base.get(key)
        if base is None:
            word = int(self._streams.seed_sequence("net.link", sender, receiver).generate_state(1, np.uint64)[0])
            base = self._base[key] = self._low + self._span * ((word >> 11) * 2.0**-53)
        return base

    def delay(self, sender: int, receiver: int) -> float:
        base = self.base_s(sender, receiver)
        return base + self._jitter() if self._jitter is not None else base


def latency_model(cfg, streams: RandomStreams) -> Latency:
    """The latency model of a ``network.latency`` section."""
    per_copy = cfg.per == "copy"
    if isinstance(cfg, ConstantLatency):
        return FixedLatency(cfg.delay_s, per_copy)
    if isinstance(cfg, PerLinkLatency):
        return LinkLatency(cfg, streams)
    rng = streams.generator("net.latency")
    if isinstance(cfg, UniformLatency):
        lo, hi = cfg.low_s, cfg.high_s
        return DrawnLatency(Draws(rng, lambda r, n: r.uniform(lo, hi, n)), cfg.support_s(), per_copy)
    if isinstance(cfg, ExponentialLatency):
        lo, scale = cfg.min_s, cfg.mean_s - cfg.min_s
        return DrawnLatency(Draws(rng, lambda r, n: lo + r.exponential(scale, n)), cfg.support_s(), per_copy)
    if isinstance(cfg, LognormalLatency):
        lo, sigma = cfg.min_s, cfg.sigma
        mu = math.log(cfg.mean_s - cfg.min_s) - sigma * sigma / 2
        return DrawnLatency(Draws(rng, lambda r, n: lo + r.lognormal(mu, sigma, n)), cfg.support_s(), per_copy)
    raise TypeError(f"unknown latency section {cfg!r}")


# --------------------------------------------------------------------------- loss


class Loss:
    """A loss model. ``split(sender, receivers, dists_m)`` decides each copy: (kept, lost) receivers, in order."""

    needs_distance = False  #: whether ``dists_m`` must hold the sender-receiver distances, metres

    def split(
        self, sender: int, receivers: Sequence[int], dists_m: Sequence[float] | None
    ) -> tuple[Sequence[int], list[int]]:
        """(kept, lost); ``kept`` may be ``receivers`` itself when nothing is lost."""
        raise NotImplementedError


class Bernoulli(Loss):
    def __init__(self, p: float, draws: Draws):
        self.p = p
        self._take = draws.take

    def split(self, sender, receivers, dists_m=None):
        p = self.p
        if p <= 0.0:
            return receivers, []
        if p >= 1.0:
            return [], receivers
        us = self._take(len(receivers))
        lost = [j for j, u in zip(receivers, us) if u < p]
        if not lost:
            return receivers, lost
        return [j for j, u in zip(receivers, us) if u >= p], lost


class DistanceLoss(Loss):
    """Loss from a delivery probability that depends on distance only."""

    needs_distance = True

    def __init__(self, draws: Draws):
        self._take = draws.take

    def delivery_p(self, dist_m: float) -> float:
        raise NotImplementedError

    def split(self, sender, receivers, dists_m):
        p = self.delivery_p
        kept: list[int] = []
        lost: list[int] = []
        for j, u, d in zip(receivers, self._take(len(receivers)), dists_m):
            (lost if u >= p(d) else kept).append(j)
        return kept, lost


class Logistic(DistanceLoss):
    def __init__(self, cfg: LogisticLoss, draws: Draws):
        super().__init__(draws)
        self._d50, self._w = cfg.d50_m, cfg.width_m

    def delivery_p(self, dist_m: float) -> float:
        """1 / (1 + exp((d - d50) / width))."""
        return 1.0 / (1.0 + math.exp(min(700.0, (dist_m - self._d50) / self._w)))


class LogDistance(DistanceLoss):
    def __init__(self, cfg: LogDistanceLoss, draws: Draws):
        super().__init__(draws)
        self._d50, self._n10, self._sigma = cfg.d50_m, 10.0 * cfg.exponent, cfg.shadowing_std_db

    def delivery_p(self, dist_m: float) -> float:
        """P(mean received power margin + shadowing >= 0) = Phi(10 n log10(d50 / d) / sigma)."""
        if dist_m <= 0.0:
            return 1.0
        margin_db = self._n10 * math.log10(self._d50 / dist_m)
        if self._sigma == 0.0:
            return 1.0 if margin_db >= 0.0 else 0.0
        return 0.5 * (1.0 + math.erf(margin_db / (self._sigma * math.sqrt(2.0))))


class GilbertElliott(Loss):
    """Per directed link, a good/bad Markov chain stepped once per copy; a link starts in its stationary law."""

    def __init__(self, cfg: GilbertElliottLoss, draws: Draws):
        self._next = draws.next
        self._g2b, self._b2g = cfg.p_good_to_bad, cfg.p_bad_to_good
        self._loss = (cfg.loss_good, cfg.loss_bad)
        self._pi_bad = cfg.stationary_bad()
        self.bad: dict[tuple[int, int], bool] = {}  #: current state of each link used so far

    def split(self, sender, receivers, dists_m=None):
        kept: list[int] = []
        lost: list[int] = []
        nxt, state = self._next, self.bad
        for j in receivers:
            key = (sender, j)
            bad = state.get(key)
            if bad is None:
                bad = nxt() < self._pi_bad
            elif bad:
                bad = not (nxt() < self._b2g)
            else:
                bad = nxt() < self._g2b
            state[key] = bad
            (lost if nxt() < self._loss[bad] else kept).append(j)
        return kept, lost


def loss_model(cfg, streams: RandomStreams) -> Loss:
    """The loss model of a ``network.loss`` section."""
    draws = Draws(streams.generator("net.loss"))
    if isinstance(cfg, BernoulliLoss):
        return Bernoulli(cfg.p, draws)
    if isinstance(cfg, LogisticLoss):
        return Logistic(cfg, draws)
    if isinstance(cfg, LogDistanceLoss):
        return LogDistance(cfg, draws)
    if isinstance(cfg, GilbertElliottLoss):
        return GilbertElliott(cfg, draws)
    raise TypeError(f"unknown loss section {cfg!r}")
