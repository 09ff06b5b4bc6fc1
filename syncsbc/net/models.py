"""Latency and loss models: when a copy arrives, and whether it is lost on the way.

Built from the ``network.latency`` and ``network.loss`` sections with ``latency_model`` and
``loss_model``, through one map per kind from section type to runtime model (``LATENCY_MODELS``,
``LOSS_MODELS``; a test keeps them covering ``scenario.network``'s sections). Every draw comes from a named seeded stream: ``net.latency`` for delays, ``net.loss``
for loss decisions, ``net.link`` (indexed by sender and receiver) for per-link base delays.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Sequence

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


def _fixed(cfg: ConstantLatency, streams: RandomStreams) -> Latency:
    return FixedLatency(cfg.delay_s, cfg.per == "copy")


def _uniform(cfg: UniformLatency, streams: RandomStreams) -> Latency:
    lo, hi = cfg.low_s, cfg.high_s
    draws = Draws(streams.generator("net.latency"), lambda r, n: r.uniform(lo, hi, n))
    return DrawnLatency(draws, cfg.support_s(), cfg.per == "copy")


def _exponential(cfg: ExponentialLatency, streams: RandomStreams) -> Latency:
    lo, scale = cfg.min_s, cfg.mean_s - cfg.min_s
    draws = Draws(streams.generator("net.latency"), lambda r, n: lo + r.exponential(scale, n))
    return DrawnLatency(draws, cfg.support_s(), cfg.per == "copy")


def _lognormal(cfg: LognormalLatency, streams: RandomStreams) -> Latency:
    lo, sigma = cfg.min_s, cfg.sigma
    mu = math.log(cfg.mean_s - cfg.min_s) - sigma * sigma / 2
    draws = Draws(streams.generator("net.latency"), lambda r, n: lo + r.lognormal(mu, sigma, n))
    return DrawnLatency(draws, cfg.support_s(), cfg.per == "copy")


#: The runtime latency model of each ``network.latency`` section type (one entry per ``LATENCY_SECTIONS``).
LATENCY_MODELS: dict[type, Callable[[Any, RandomStreams], Latency]] = {
    ConstantLatency: _fixed,
    UniformLatency: _uniform,
    ExponentialLatency: _exponential,
    LognormalLatency: _lognormal,
    PerLinkLatency: LinkLatency,
}


def latency_model(cfg, streams: RandomStreams) -> Latency:
    """The latency model of a ``network.latency`` section."""
    return _build(LATENCY_MODELS, cfg, streams)


def _build(models: dict, cfg, streams: RandomStreams):
    build = models.get(type(cfg))
    if build is None:
        raise TypeError(f"no runtime model for the section {type(cfg).__name__}")
    return build(cfg, streams)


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


def _loss_draws(streams: RandomStreams) -> Draws:
    return Draws(streams.generator("net.loss"))


#: The runtime loss model of each ``network.loss`` section type (one entry per ``LOSS_SECTIONS``).
LOSS_MODELS: dict[type, Callable[[Any, RandomStreams], Loss]] = {
    BernoulliLoss: lambda cfg, streams: Bernoulli(cfg.p, _loss_draws(streams)),
    LogisticLoss: lambda cfg, streams: Logistic(cfg, _loss_draws(streams)),
    LogDistanceLoss: lambda cfg, streams: LogDistance(cfg, _loss_draws(streams)),
    GilbertElliottLoss: lambda cfg, streams: GilbertElliott(cfg, _loss_draws(streams)),
}


def loss_model(cfg, streams: RandomStreams) -> Loss:
    """The loss model of a ``network.loss`` section (its draws from the ``net.loss`` stream)."""
    return _build(LOSS_MODELS, cfg, streams)
