"""Scenario section ``classifier``: which SBC model each robot runs, its window and stride, the oracle."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator

from .base import Section
from ..core.classes import CLASSES

#: Defaults used when no checkpoint supplies them (the oracle): the authors' 600 samples slid by 30.
DEFAULT_WINDOW = 600
DEFAULT_STRIDE = 30


class OracleConfig(Section):
    """A stand-in classifier that knows each robot's true behavior and errs on purpose.

    Each due window's predicted class is drawn from row ``truth`` of ``confusion`` (or, without one, is the
    truth with probability ``accuracy`` and otherwise uniform among the other classes); its probability
    vector is ``(1 - spread) * one_hot(predicted) + spread * u`` with ``u`` drawn from a flat Dirichlet.
    """

    accuracy: float = Field(0.95, ge=0, le=1, description="Probability the predicted class is the true one.")
    confusion: list[list[float]] | None = Field(
        None,
        description=(
            "Row-stochastic matrix P[true][predicted] over (aggregation, cyclic_pursuit, dispersal); "
            "replaces accuracy when given."
        ),
    )
    spread: float = Field(
        0.3, ge=0, le=1, description="Probability mass spread by Dirichlet noise over all classes (dimensionless)."
    )

    @field_validator("confusion")
    @classmethod
    def _stochastic(cls, m: list[list[float]] | None) -> list[list[float]] | None:
        if m is None:
            return m
        n = len(CLASSES)
        if len(m) != n or any(len(row) != n for row in m):
            raise ValueError(f"confusion must be {n} x {n}")
        for i, row in enumerate(m):
            if any(v < 0 for v in row) or abs(sum(row) - 1.0) > 1e-6:
                raise ValueError(f"confusion row {i} must be non-negative and sum to 1")
        return m


class ClassifierConfig(Section):
    """The swarm behavior classifier every robot runs on its own ToF stream."""

    model: str = Field(
        "builtin",
        description="'builtin' (the bundled TCN), 'oracle' (see oracle), or a checkpoint path from 'syncsbc train'.",
    )
    window: int | None = Field(
        None,
        ge=1,
        description=(
            f"Window length T, samples. Default: the checkpoint's ({DEFAULT_WINDOW} for the oracle); a "
            "value that differs from the checkpoint's is an error."
        ),
    )
    stride: int | None = Field(
        None, ge=1, description=f"Samples between a robot's windows. Default: the checkpoint's ({DEFAULT_STRIDE} for the oracle)."
    )
    max_batch: int = Field(
        64, ge=1,
        description=(
            "Most windows per forward pass; a larger flush is chunked. On CPU, chunks of 1000 windows of the "
            "width-128 TCN ran at 0.6x the one-at-a-time rate (memory), chunks of 16-64 at parity."
        ),
    )
    inference: Literal["streaming", "windowed"] = Field(
        "streaming",
        description=(
            "How a TCN checkpoint classifies the windows: 'streaming' keeps each robot's per-layer activations "
            "over its stream (a window costs its stride's new samples plus the window's first receptive-field "
            "samples); 'windowed' runs every window through the whole network (the reference path). Both give "
            "the same predictions to float rounding; other architectures and the oracle always run windowed."
        ),
    )
    oracle: OracleConfig = Field(default_factory=OracleConfig)

    @field_validator("model")
    @classmethod
    def _nonempty(cls, v: str) -> str:
        if not v.strip():
            raise ValueError("model must be 'builtin', 'oracle' or a checkpoint path")
        return v.strip()
