"""The Scenario: every section of a scenario file, validated."""

from __future__ import annotations

from pathlib import Path

from pydantic import Field, ValidationInfo, field_validator, model_validator

from .base import Section, check_name
from .behavior import BehaviorConfig, ControlConfig
from .classifier import ClassifierConfig
from .faults import FaultsConfig, check_faults
from .limits import check_limits
from .measure import MetricsConfig, OutputConfig
from .plugins import PluginError, check_params, resolve_protocol
from .network import NetworkConfig, check_network
from .protocol import ProtocolConfig, default_protocol
from .world import ArenaConfig, PhysicsConfig, RobotsConfig, SensorConfig, check_placement


class Scenario(Section):
    """A complete, validated experiment description. Every field has a default."""

    name: str = Field("scenario", description="Short name used in run directory names and reports.")
    description: str = Field("", description="Free text.")
    seed: int = Field(0, ge=0, description="Root seed; every random stream derives from it.")
    duration_s: float = Field(120.0, gt=0, description="Simulated duration, seconds.")
    arena: ArenaConfig = Field(default_factory=ArenaConfig)
    robots: RobotsConfig = Field(default_factory=RobotsConfig)
    physics: PhysicsConfig = Field(default_factory=PhysicsConfig)
    sensor: SensorConfig = Field(default_factory=SensorConfig)
    control: ControlConfig = Field(default_factory=ControlConfig)
    behavior: BehaviorConfig = Field(default_factory=BehaviorConfig)
    metrics: MetricsConfig = Field(default_factory=MetricsConfig)
    output: OutputConfig = Field(default_factory=OutputConfig)
    classifier: ClassifierConfig = Field(default_factory=ClassifierConfig)
    network: NetworkConfig = Field(default_factory=NetworkConfig)
    faults: FaultsConfig = Field(default_factory=FaultsConfig)
    protocol: ProtocolConfig = Field(default_factory=default_protocol)

    @field_validator("name")
    @classmethod
    def _plain_name(cls, name: str) -> str:
        return check_name(name)

    @model_validator(mode="after")
    def _cross_checks(self, info: ValidationInfo) -> "Scenario":
        check_limits(self)
        if ":" in self.protocol.stack:  # a user protocol: import it and check its params now, not mid-run
            search_dirs = (info.context or {}).get("search_dirs", ())
            try:
                protocol_class = resolve_protocol(self.protocol.stack, search_dirs)
            except PluginError as exc:
                raise ValueError(f"protocol.stack: {exc}") from None
            try:
                check_params(protocol_class, self.protocol.params)
            except PluginError as exc:
                raise ValueError(f"protocol.{exc}") from None
        tick_hz = 1.0 / self.physics.dt_s
        for where, rate in (("metrics.rate_hz", self.metrics.rate_hz), ("output.robots_rate_hz", self.output.robots_rate_hz)):
            if rate > tick_hz * (1 + 1e-9):
                raise ValueError(f"{where}: {rate:g} Hz is above the physics tick rate 1/physics.dt_s = {tick_hz:g} Hz")
        # Files named by the scenario are read when the run starts (relative to the current directory):
        # a missing one is refused here, naming its field, not minutes into a run.
        model = self.classifier.model
        if self.protocol.stack != "none" and model not in ("builtin", "oracle") and not Path(model).is_file():
            raise ValueError(f"classifier.model: checkpoint {model!r} not found (a path from the current directory, "
                             "'builtin' or 'oracle')")
        bands = self.metrics.bands
        if not bands.startswith("builtin") and not Path(bands).is_file():
            raise ValueError(f"metrics.bands: bands file {bands!r} not found (a path from the current directory, "
                             "'builtin' or 'builtin:NAME')")
        n = self.robots.count
        for i, ov in enumerate(self.behavior.overrides):
            bad = [r for r in ov.robots if not 0 <= r < n]
            if bad:
                raise ValueError(f"behavior.overrides.{i}.robots: robot(s) {bad} do not exist (count is {n})")
        check_placement(self.arena, self.robots)
        check_network(self.network, n)
        check_faults(self.faults, n)
        return self
