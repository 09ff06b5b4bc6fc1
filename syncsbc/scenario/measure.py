"""Scenario sections for measurement and output."""

from __future__ import annotations

from pydantic import Field, field_validator

from ..core.bands import unknown_named_bands
from .base import Section


class MetricsConfig(Section):
    rate_hz: float = Field(10.0, gt=0, description="Swarm-metric sampling rate, Hz.")
    bands: str = Field(
        "builtin",
        description="Convergence bands: 'builtin' (shipped defaults, 8 robots), 'builtin:NAME' (another shipped set, "
        "e.g. builtin:robots-16; docs/metrics.md) or a path to a bands JSON from 'syncsbc calibrate'.",
    )
    hold_s: float | None = Field(
        None, gt=0, description="Override the bands' hold time: metrics must stay in band this long, seconds."
    )

    @field_validator("bands")
    @classmethod
    def _shipped_name(cls, bands: str) -> str:
        """A ``builtin:NAME`` must name a shipped set (a path is checked when the run loads it)."""
        problem = unknown_named_bands(bands)
        if problem:
            raise ValueError(problem)
        return bands


class OutputConfig(Section):
    robots_rate_hz: float = Field(10.0, gt=0, description="Rate of rows in robots.csv, Hz.")
    tof_stream: bool = Field(True, description="Write every ToF sample of every robot to tof.npz.")
