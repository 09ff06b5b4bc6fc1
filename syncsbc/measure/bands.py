"""Convergence bands: per behavior, an allowed (lo, hi) range for some swarm metrics plus a hold time.

A swarm shows a behavior while every banded metric lies in its range (ends included; a NaN is outside);
the ground-truth convergence time t_GT is when it enters and then stays for ``hold_s`` seconds
(``syncsbc.measure.convergence``). Bands are stored as JSON::

    {"format": "syncsbc-bands/1", "notes": "...", "fit": {...},
     "behaviors": {"aggregation": {"hold_s": 5.0,
                                   "bands": {"scatter": {"lo": null, "hi": 0.05}, ...}}}}

``null`` is an open end. A band with ``"abs": true`` bounds the metric's magnitude (for signed metrics
such as group rotation, whose sign is the direction of turning). ``fit`` is free-form provenance.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..core.bands import BANDS_FOLDER, BUILTIN, DEFAULT_BANDS_FILE, shipped_name, unknown_named_bands
from ..errors import UserError
from .metrics import METRIC_NAMES

FORMAT = "syncsbc-bands/1"


@dataclass(frozen=True)
class Band:
    """An allowed range [lo, hi] of one metric, in that metric's unit; ``abs`` compares |value|."""

    lo: float = -math.inf
    hi: float = math.inf
    abs: bool = False

    def __post_init__(self) -> None:
        if math.isnan(self.lo) or math.isnan(self.hi) or self.lo > self.hi:
            raise ValueError(f"a band needs lo <= hi, got [{self.lo}, {self.hi}]")

    def contains(self, value: float | np.ndarray) -> bool | np.ndarray:
        """Whether value (scalar or array) lies in the band; NaN does not."""
        x = np.abs(value) if self.abs else np.asarray(value)
        inside = (x >= self.lo) & (x <= self.hi)
        return bool(inside) if np.ndim(inside) == 0 else inside

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"lo": _finite_or_none(self.lo), "hi": _finite_or_none(self.hi)}
        if self.abs:
            d["abs"] = True
        return d


@dataclass(frozen=True)
class BehaviorBands:
    """The bands of one behavior: metric name -> Band, and the hold time in seconds."""

    bands: Mapping[str, Band]
    hold_s: float

    def __post_init__(self) -> None:
        if not self.bands:
            raise ValueError("a behavior needs at least one banded metric")
        unknown = sorted(set(self.bands) - set(METRIC_NAMES))
        if unknown:
            raise ValueError(f"unknown metric(s) {unknown}; expected some of {', '.join(METRIC_NAMES)}")
        if not (self.hold_s >= 0 and math.isfinite(self.hold_s)):
            raise ValueError(f"hold_s must be a finite number >= 0, got {self.hold_s}")

    def inside(self, values: Mapping[str, float | np.ndarray]) -> bool | np.ndarray:
        """Whether all banded metrics are in band; values are scalars (one sample) or equal-length arrays."""
        result: Any = True
        for name, band in self.bands.items():
            if name not in values:
                raise KeyError(f"metric {name!r} is banded but missing from the values")
            result = result & band.contains(values[name])
        return result

    def to_dict(self) -> dict[str, Any]:
        return {"hold_s": self.hold_s, "bands": {k: b.to_dict() for k, b in self.bands.items()}}


@dataclass(frozen=True)
class Bands:
    """Convergence bands for several behaviors (keys of ``behaviors``: 'aggregation', 'dispersal', ...)."""

    behaviors: Mapping[str, BehaviorBands]
    notes: str = ""
    fit: Mapping[str, Any] = field(default_factory=dict)

    def __contains__(self, behavior: object) -> bool:
        return behavior in self.behaviors

    def __getitem__(self, behavior: str) -> BehaviorBands:
        try:
            return self.behaviors[behavior]
        except KeyError:
            raise UserError(
                f"no convergence bands for behavior {behavior!r}; bands exist for {', '.join(self.behaviors) or 'none'}"
            ) from None

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "notes": self.notes,
            "fit": dict(self.fit),
            "behaviors": {k: v.to_dict() for k, v in sorted(self.behaviors.items())},
        }

    @classmethod
    def from_dict(cls, data: Any, *, source: str = "bands") -> "Bands":
        """Build from the JSON structure; a malformed one raises UserError naming source and field."""
        if not isinstance(data, dict):
            raise UserError("expected a JSON object", source=source)
        if data.get("format", FORMAT) != FORMAT:
            raise UserError(f"expected {FORMAT!r}, got {data.get('format')!r}", source=source, field="format")
        extra = sorted(set(data) - {"format", "notes", "fit", "behaviors"})
        if extra:
            raise UserError(f"unknown key(s) {extra}", source=source)
        raw = data.get("behaviors")
        if not isinstance(raw, dict) or not raw:
            raise UserError("expected an object of behaviors", source=source, field="behaviors")
        behaviors = {}
        for name, spec in raw.items():
            where = f"behaviors.{name}"
            try:
                behaviors[name] = _behavior_from_dict(spec)
            except (TypeError, ValueError, KeyError) as exc:
                raise UserError(str(exc).strip("'\""), source=source, field=where) from None
        fit = data.get("fit", {})
        if not isinstance(fit, dict):
            raise UserError("expected an object", source=source, field="fit")
        return cls(behaviors=behaviors, notes=str(data.get("notes", "")), fit=fit)

    def save(self, path: str | Path) -> None:
        """Write as indented JSON."""
        Path(path).write_text(json.dumps(self.to_dict(), indent=2) + "\n", encoding="utf-8")


def _finite_or_none(x: float) -> float | None:
    return None if math.isinf(x) else float(x)


def _bound(value: Any, default: float, name: str) -> float:
    if value is None:
        return default
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name}: expected a number or null, got {value!r}")
    return float(value)


def _behavior_from_dict(spec: Any) -> BehaviorBands:
    if not isinstance(spec, dict):
        raise ValueError("expected an object with hold_s and bands")
    extra = sorted(set(spec) - {"hold_s", "bands"})
    if extra:
        raise ValueError(f"unknown key(s) {extra}")
    if "hold_s" not in spec or "bands" not in spec:
        raise ValueError("needs both hold_s and bands")
    hold = _bound(spec["hold_s"], math.nan, "hold_s")
    raw = spec["bands"]
    if not isinstance(raw, dict):
        raise ValueError("bands: expected an object of metric -> {lo, hi}")
    bands = {}
    for metric, b in raw.items():
        if not isinstance(b, dict) or set(b) - {"lo", "hi", "abs"}:
            raise ValueError(f"bands.{metric}: expected an object with lo, hi and optionally abs")
        if not isinstance(b.get("abs", False), bool):
            raise ValueError(f"bands.{metric}.abs: expected true or false")
        try:
            bands[metric] = Band(
                lo=_bound(b.get("lo"), -math.inf, "lo"),
                hi=_bound(b.get("hi"), math.inf, "hi"),
                abs=b.get("abs", False),
            )
        except ValueError as exc:
            raise ValueError(f"bands.{metric}: {exc}") from None
    return BehaviorBands(bands=bands, hold_s=hold)


def builtin_bands_text() -> str:
    """The shipped default_bands.json, as text."""
    return resources.files("syncsbc.measure").joinpath(DEFAULT_BANDS_FILE).read_text(encoding="utf-8")


def load_bands(spec: str | Path) -> Bands:
    """Bands from ``"builtin"`` (the shipped defaults), ``"builtin:NAME"`` (a shipped set of
    :data:`~syncsbc.core.bands.SHIPPED_BANDS`) or a JSON file path; UserError if missing or invalid."""
    if str(spec) == BUILTIN:
        return Bands.from_dict(json.loads(builtin_bands_text()), source="builtin bands")
    name = shipped_name(str(spec))
    if name is not None:
        problem = unknown_named_bands(str(spec))
        if problem:
            raise UserError(problem, source="metrics.bands")
        text = resources.files("syncsbc.measure").joinpath(BANDS_FOLDER, f"{name}.json").read_text(encoding="utf-8")
        return Bands.from_dict(json.loads(text), source=f"builtin:{name} bands")
    path = Path(spec)
    if not path.is_file():
        raise UserError("bands file not found (give a path to a bands JSON, 'builtin' or 'builtin:NAME')", source=str(path))
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"cannot read: {exc}", source=str(path)) from None
    except json.JSONDecodeError as exc:
        raise UserError(f"invalid JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}", source=str(path)) from None
    return Bands.from_dict(data, source=str(path))
