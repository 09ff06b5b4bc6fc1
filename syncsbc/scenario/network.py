"""Scenario section ``network``: who hears whom (radius, occlusion), when (latency), whether (loss, capacity).

Latency and loss are tagged by ``model:``; each model's parameters carry their unit in their name.
The medium (``syncsbc.net.medium``) reads this section, and builds each latency and loss model from
its section through one map (``syncsbc.net.models``); faults live in ``faults`` (``scenario/faults.py``).
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal, Union

from pydantic import Discriminator, Field, Tag, model_validator

from .base import Section

#: Communication radius r_c, metres (the paper's fixed-radius experiments use 0.8 m).
DEFAULT_RADIUS_M = 0.8

Per = Literal["transmission", "copy"]
_PER_DESCRIPTION = (
    "'transmission': one draw per broadcast, so every receiver hears it at the same instant (a radio "
    "broadcast is one transmission); 'copy': an independent draw for each receiver."
)


def tagged_union(kind: str, *classes: type[Section]) -> Any:
    """A union of sections told apart by their ``model`` key, with one-line errors for unknown models.

    Tags are the class names (capitalised), which the scenario loader leaves out of error locations.
    """
    names = {cls.model_fields["model"].default: cls.__name__ for cls in classes}
    default = next(iter(names))

    def pick(value: Any) -> str | None:
        model = value.get("model", default) if isinstance(value, dict) else getattr(value, "model", None)
        return names.get(model) if isinstance(model, str) else None

    members = tuple(Annotated[cls, Tag(cls.__name__)] for cls in classes)
    return Annotated[
        Union[members],  # type: ignore[valid-type]
        Discriminator(
            pick,
            custom_error_type=f"unknown_{kind}_model",
            custom_error_message=f"unknown {kind} model; expected one of {', '.join(names)}",
        ),
    ]


# --------------------------------------------------------------------------- latency


class ConstantLatency(Section):
    """Every copy waits exactly ``delay_s``."""

    model: Literal["constant"] = "constant"
    delay_s: float = Field(0.01, ge=0, description="Delay from the end of transmission to hand-off, seconds.")
    per: Per = Field("transmission", description=_PER_DESCRIPTION)

    def support_s(self) -> tuple[float, float]:
        """Smallest and largest possible delay, seconds."""
        return self.delay_s, self.delay_s


class UniformLatency(Section):
    """Delay uniform on [low_s, high_s]."""

    model: Literal["uniform"] = "uniform"
    low_s: float = Field(0.0, ge=0, description="Smallest delay, seconds.")
    high_s: float = Field(0.02, ge=0, description="Largest delay, seconds.")
    per: Per = Field("transmission", description=_PER_DESCRIPTION)

    @model_validator(mode="after")
    def _ordered(self) -> "UniformLatency":
        if self.high_s < self.low_s:
            raise ValueError(f"high_s ({self.high_s}) must be at least low_s ({self.low_s})")
        return self

    def support_s(self) -> tuple[float, float]:
        return self.low_s, self.high_s


class ExponentialLatency(Section):
    """Delay = min_s + an exponential variate, so that the mean delay is mean_s."""

    model: Literal["exponential"] = "exponential"
    min_s: float = Field(0.0, ge=0, description="Smallest delay, seconds.")
    mean_s: float = Field(0.05, gt=0, description="Mean delay (min_s included), seconds; above min_s.")
    per: Per = Field("transmission", description=_PER_DESCRIPTION)

    @model_validator(mode="after")
    def _mean_above_min(self) -> "ExponentialLatency":
        if self.mean_s <= self.min_s:
            raise ValueError(f"mean_s ({self.mean_s}) must exceed min_s ({self.min_s})")
        return self

    def support_s(self) -> tuple[float, float]:
        return self.min_s, math.inf


class LognormalLatency(Section):
    """Delay = min_s + a lognormal variate of shape sigma, so that the mean delay is mean_s."""

    model: Literal["lognormal"] = "lognormal"
    min_s: float = Field(0.0, ge=0, description="Smallest delay, seconds.")
    mean_s: float = Field(0.05, gt=0, description="Mean delay (min_s included), seconds; above min_s.")
    sigma: float = Field(0.5, gt=0, le=5, description="Shape: std of the underlying normal (dimensionless).")
    per: Per = Field("transmission", description=_PER_DESCRIPTION)

    @model_validator(mode="after")
    def _mean_above_min(self) -> "LognormalLatency":
        if self.mean_s <= self.min_s:
            raise ValueError(f"mean_s ({self.mean_s}) must exceed min_s ({self.min_s})")
        return self

    def support_s(self) -> tuple[float, float]:
        return self.min_s, math.inf


class PerLinkLatency(Section):
    """Each directed link gets a fixed base delay (seeded, uniform) plus exponential jitter per copy."""

    model: Literal["per_link"] = "per_link"
    base_low_s: float = Field(0.005, ge=0, description="Smallest per-link base delay, seconds.")
    base_high_s: float = Field(0.03, ge=0, description="Largest per-link base delay, seconds.")
    jitter_mean_s: float = Field(0.005, ge=0, description="Mean of the exponential jitter per copy, seconds.")

    @model_validator(mode="after")
    def _ordered(self) -> "PerLinkLatency":
        if self.base_high_s < self.base_low_s:
            raise ValueError(f"base_high_s ({self.base_high_s}) must be at least base_low_s ({self.base_low_s})")
        return self

    @property
    def per(self) -> Per:
        """Always 'copy': the base differs from link to link."""
        return "copy"

    def support_s(self) -> tuple[float, float]:
        return self.base_low_s, (self.base_high_s if self.jitter_mean_s == 0 else math.inf)


#: Every latency section; ``syncsbc.net.models.LATENCY_MODELS`` maps each to its runtime model.
LATENCY_SECTIONS = (ConstantLatency, UniformLatency, ExponentialLatency, LognormalLatency, PerLinkLatency)
LatencyConfig = tagged_union("latency", *LATENCY_SECTIONS)


# --------------------------------------------------------------------------- loss


class BernoulliLoss(Section):
    """Each copy is lost independently with probability p."""

    model: Literal["bernoulli"] = "bernoulli"
    p: float = Field(0.0, ge=0, le=1, description="Loss probability per copy (dimensionless, 0 to 1).")


class LogisticLoss(Section):
    """Delivery probability falls off near the range edge: 1 / (1 + exp((d - d50_m) / width_m))."""

    model: Literal["logistic"] = "logistic"
    d50_m: float = Field(0.7, gt=0, description="Distance at which half the copies arrive, metres.")
    width_m: float = Field(0.05, gt=0, description="Width of the fall-off, metres.")


class LogDistanceLoss(Section):
    """Log-distance path loss with log-normal shadowing and a receive threshold.

    Received power falls by 10 * exponent dB per decade of distance; a copy arrives when the received
    power, plus Gaussian shadowing of shadowing_std_db, clears the receiver's threshold. The threshold is
    given as d50_m, the distance at which the mean received power equals it, so that the delivery
    probability is Phi(10 * exponent * log10(d50_m / d) / shadowing_std_db).
    """

    model: Literal["log_distance"] = "log_distance"
    exponent: float = Field(2.5, gt=0, le=10, description="Path-loss exponent (dimensionless; 2 = free space).")
    d50_m: float = Field(0.7, gt=0, description="Distance where mean received power equals the threshold, metres.")
    shadowing_std_db: float = Field(4.0, ge=0, description="Std of the shadowing, dB (0: a hard cut at d50_m).")


class GilbertElliottLoss(Section):
    """Burst loss: each directed link is a two-state (good/bad) Markov chain stepped once per copy."""

    model: Literal["gilbert_elliott"] = "gilbert_elliott"
    p_good_to_bad: float = Field(0.02, ge=0, le=1, description="Probability per copy of going good -> bad.")
    p_bad_to_good: float = Field(0.25, ge=0, le=1, description="Probability per copy of going bad -> good.")
    loss_good: float = Field(0.0, ge=0, le=1, description="Loss probability in the good state.")
    loss_bad: float = Field(0.8, ge=0, le=1, description="Loss probability in the bad state.")

    def stationary_bad(self) -> float:
        """Long-run fraction of copies sent in the bad state (0 when the chain never leaves good)."""
        total = self.p_good_to_bad + self.p_bad_to_good
        return self.p_good_to_bad / total if total > 0 else 0.0


#: Every loss section; ``syncsbc.net.models.LOSS_MODELS`` maps each to its runtime model.
LOSS_SECTIONS = (BernoulliLoss, LogisticLoss, LogDistanceLoss, GilbertElliottLoss)
LossConfig = tagged_union("loss", *LOSS_SECTIONS)


# --------------------------------------------------------------------------- the rest


class RobotRange(Section):
    """A transmit radius for chosen robots: robot j hears robot i when their distance <= i's radius."""

    robots: list[int] = Field(min_length=1, description="Robot indices (0-based).")
    radius_m: float = Field(DEFAULT_RADIUS_M, gt=0, description="Their transmit radius, metres.")


class OcclusionConfig(Section):
    robots: bool = Field(False, description="A robot body lying across the line of sight blocks the link.")
    walls: bool = Field(
        False,
        description="Obstacle segments the kernel hands the medium block links (the arena's own walls, being "
        "convex, never block a link between two robots inside it).",
    )


class CapacityConfig(Section):
    bitrate_bps: float | None = Field(
        None, gt=0, description="Radio bitrate, bits per second; a message is on air size*8/bitrate s. None: instant."
    )
    queue_limit: int | None = Field(
        None, ge=0, description="Messages that may wait behind the one on air; more are dropped (queue_full)."
    )
    collisions: bool = Field(
        False, description="Copies whose on-air intervals overlap at one receiver are all lost (collision)."
    )

    @model_validator(mode="after")
    def _needs_bitrate(self) -> "CapacityConfig":
        if self.bitrate_bps is None:
            if self.queue_limit is not None:
                raise ValueError("queue_limit needs bitrate_bps (without a bitrate nothing ever waits)")
            if self.collisions:
                raise ValueError("collisions needs bitrate_bps (without a bitrate nothing is ever on air)")
        return self


class NetworkConfig(Section):
    """The broadcast medium: radius graph, latency, loss, capacity."""

    radius_m: float = Field(DEFAULT_RADIUS_M, gt=0, description="Communication radius r_c, metres.")
    ranges: list[RobotRange] = Field(
        default_factory=list, description="Per-robot transmit radii (asymmetric links); others use radius_m."
    )
    range_check: Literal["send", "delivery", "both"] = Field(
        "send",
        description="When the receiver must be within range: at send time, at delivery time (the authors "
        "effectively judged at read time), or both.",
    )
    delivery_margin_m: float = Field(
        0.1,
        ge=0,
        description="With range_check 'delivery': robots this far beyond the radius at send time are "
        "candidates too, in case they come into range before delivery, metres.",
    )
    latency: LatencyConfig = Field(default_factory=ConstantLatency)
    ordering: Literal["fifo", "none"] = Field(
        "fifo", description="'fifo': each link delivers in send order; 'none': copies may overtake each other."
    )
    duplicate_p: float = Field(
        0.0, ge=0, le=1, description="Probability a delivered copy arrives a second time (own latency draw)."
    )
    loss: LossConfig = Field(default_factory=BernoulliLoss)
    occlusion: OcclusionConfig = Field(default_factory=OcclusionConfig)
    capacity: CapacityConfig = Field(default_factory=CapacityConfig)

    def radii_m(self, n_robots: int) -> list[float]:
        """Transmit radius of each robot, metres."""
        radii = [self.radius_m] * n_robots
        for entry in self.ranges:
            for r in entry.robots:
                radii[r] = entry.radius_m
        return radii


def check_network(network: NetworkConfig, n_robots: int) -> None:
    """Raise ValueError (naming the field) when ``network`` names robots that do not exist."""
    seen: dict[int, int] = {}
    for i, entry in enumerate(network.ranges):
        bad = [r for r in entry.robots if not 0 <= r < n_robots]
        if bad:
            raise ValueError(f"network.ranges.{i}.robots: robot(s) {bad} do not exist (count is {n_robots})")
        for r in entry.robots:
            if r in seen:
                raise ValueError(f"network.ranges.{i}.robots: robot {r} already has a radius in network.ranges.{seen[r]}")
            seen[r] = i
