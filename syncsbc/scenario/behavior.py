"""Scenario sections for control: the controller schedule, detection rule and per-robot overrides."""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import AfterValidator, Field, model_validator

from ..core.classes import Behavior
from ..core.controllers import KNOWN_CONTROLLERS, known_id
from .base import Section


class ControllerSpec(Section):
    """A binary controller given inline: (V_f, a_f) when nothing is detected, (V_t, a_t) when a robot is."""

    v_f_mps: float = Field(description="Linear speed when nothing is detected, m/s.")
    omega_f_radps: float = Field(description="Angular speed when nothing is detected, rad/s.")
    v_t_mps: float = Field(description="Linear speed when a robot is detected, m/s.")
    omega_t_radps: float = Field(description="Angular speed when a robot is detected, rad/s.")
    behavior: Behavior | None = Field(None, description="Behavior label this controller produces, if known.")
    name: str = Field("custom", description="Name shown in journals and plots.")


def _known_id(name: str) -> str:
    key = known_id(name)
    if key is None:
        raise ValueError(f"unknown controller id {name!r}; expected one of {', '.join(KNOWN_CONTROLLERS)}")
    return key


ControllerRef = Union[Annotated[str, AfterValidator(_known_id)], ControllerSpec]


class DetectionConfig(Section):
    rule: Literal["authors", "threshold"] = Field(
        "authors",
        description=(
            "'authors': detected when ToF < multiplier x threshold_m (the authors' controller node uses "
            "2 x 0.6 m = 1.2 m); 'threshold': detected when ToF < threshold_m."
        ),
    )
    threshold_m: float = Field(0.6, gt=0, description="Detection threshold th, metres.")
    multiplier: float = Field(2.0, gt=0, description="Factor on threshold_m under the 'authors' rule.")
    targets: Literal["robots", "anything"] = Field(
        "robots",
        description=(
            "What a close reading must have hit to count: 'robots' (the binary robot-detecting sensor the "
            "known controllers were evolved with; walls never trigger) or 'anything' (a raw ToF threshold, "
            "walls trigger too; in the 1.71 m x 1.42 m arena this breaks all nine controllers, see docs/world.md)."
        ),
    )

    @property
    def effective_m(self) -> float:
        """Distance below which a reading counts as 'robot detected', metres."""
        return self.threshold_m * (self.multiplier if self.rule == "authors" else 1.0)


class SwitchCondition(Section):
    """When a schedule step ends. Give exactly one of time_s or on_sync."""

    time_s: float | None = Field(None, ge=0, description="End this step at this simulated time, seconds.")
    on_sync: Behavior | Literal["own"] | None = Field(
        None,
        description=(
            "End this step for a robot when its own synchronized belief names this behavior "
            "('own': the behavior of the step's controller). Raised by the protocol stack."
        ),
    )
    delay_s: float = Field(0.0, ge=0, description="Wait this long after the condition before switching, seconds.")

    @model_validator(mode="after")
    def _exactly_one(self) -> "SwitchCondition":
        if (self.time_s is None) == (self.on_sync is None):
            raise ValueError("give exactly one of time_s or on_sync")
        return self


class ScheduleStep(Section):
    controller: ControllerRef = Field(description="Known controller id (C1..C3, D1..D3, A1..A3) or an inline spec.")
    until: SwitchCondition | None = Field(None, description="When to move to the next step; none for the last step.")


class RobotOverride(Section):
    """Per-robot deviations, for anomaly scenarios."""

    robots: list[int] = Field(min_length=1, description="Robot indices (0-based) this override applies to.")
    halted: bool = Field(False, description="The robot never moves (v = omega = 0).")
    controller: ControllerRef | None = Field(None, description="Run this controller instead of the schedule.")
    from_s: float = Field(0.0, ge=0, description="Override starts at this time, seconds.")

    @model_validator(mode="after")
    def _something(self) -> "RobotOverride":
        if not self.halted and self.controller is None:
            raise ValueError("an override needs halted: true or a controller")
        if self.halted and self.controller is not None:
            raise ValueError("an override is either halted or runs another controller, not both")
        return self


class BehaviorConfig(Section):
    schedule: list[ScheduleStep] = Field(
        default_factory=lambda: [ScheduleStep(controller="A1")],
        min_length=1,
        description="Controllers in order; every step but the last needs an 'until'.",
    )
    detection: DetectionConfig = Field(default_factory=DetectionConfig)
    overrides: list[RobotOverride] = Field(default_factory=list)

    @model_validator(mode="after")
    def _until(self) -> "BehaviorConfig":
        for i, step in enumerate(self.schedule[:-1]):
            if step.until is None:
                raise ValueError(f"schedule step {i} needs 'until' (only the last step may omit it)")
        return self


class ControlConfig(Section):
    rate_hz: float = Field(20.0, gt=0, description="On-board control loop rate, Hz (HeRo firmware 20).")
    boot_jitter_s: float = Field(
        0.5,
        ge=0,
        description=(
            "Each robot starts its protocol stack at a seeded uniform random time in [0, boot_jitter_s], "
            "seconds, so robots' periodic timers are not in lockstep (0: all start together)."
        ),
    )
