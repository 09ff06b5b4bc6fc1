"""The generalisation benchmark (``syncsbc evaluate MODEL --conditions FILE``): a classifier scored on
freshly simulated episodes of held-out conditions.

A conditions file (YAML) holds ``defaults`` and a list of ``conditions``; each condition is a ``name`` plus
any of the keys below, over the defaults::

    defaults: {seeds: [1000], duration_s: 150, min_start_s: 60, unconverged: keep, stride: 150, target: 0.95}
    conditions:
      - {name: paper arena, target: 0.97}
      - {name: arena 2.2 x 1.8 m, set: [arena.width_m=2.2, arena.height_m=1.8]}
      - {name: 5 robots, robots: [5]}
      - {name: "+-20% variants", variants: 2, variant_scale: 0.2, variants_only: true}

``set`` lists scenario overrides (``key.path=value``); ``robots``, ``controllers``, ``seeds``,
``duration_s``, ``min_start_s``, ``settle_s``, ``unconverged``, ``variants``, ``variant_scale`` and
``variant_seed`` are :class:`~.episodes.DatagenConfig`'s; ``scenario`` a base scenario file (relative to the
conditions file); ``variants_only`` scores the seeded variants alone; ``stride`` (samples) cuts the windows
(every window of each robot's whole stream is scored: held-out episodes are not split); ``target`` is the
accuracy to meet. Each
condition's episodes are simulated (physics only), windowed and scored: accuracy and macro F1 per condition,
with the target met or short by how much.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..errors import UserError

#: Keys a condition (or the defaults) may hold.
CONDITION_KEYS = ("name", "set", "scenario", "robots", "controllers", "seeds", "duration_s", "min_start_s",
                  "settle_s", "unconverged", "variants", "variant_scale", "variant_seed", "variants_only",
                  "stride", "target")
DEFAULTS: dict[str, Any] = {"seeds": [1000], "duration_s": 150.0, "min_start_s": 60.0, "unconverged": "keep",
                            "stride": 150, "target": 0.95}
#: The shipped conditions file (package data).
SHIPPED = "conditions/generalisation.yaml"


@dataclass
class HeldOut:
    """One held-out condition, resolved over the defaults."""

    name: str
    overrides: list[str] = field(default_factory=list)
    scenario: str | None = None
    datagen: dict[str, Any] = field(default_factory=dict)  #: DatagenConfig keywords
    variants_only: bool = False
    stride: int | None = None
    target: float = 0.95


@dataclass
class ConditionResult:
    """Scores of one condition: episodes kept of simulated, windows, accuracy, macro F1, the target."""

    name: str
    episodes: int
    kept: int
    windows: int
    accuracy: float
    macro_f1: float
    target: float
    f1: list[float | None]
    confusion: list[list[int]]

    @property
    def met(self) -> bool:
        return self.accuracy >= self.target

    def verdict(self) -> str:
        return "met" if self.met else f"short by {self.target - self.accuracy:.4f}"


def shipped_path() -> Path:
    """The shipped generalisation conditions file."""
    from importlib.resources import files

    return Path(str(files("syncsbc.scenarios").joinpath(SHIPPED)))


def load_conditions(path: str | Path) -> list[HeldOut]:
    """Read and check a conditions file; any defect is a one-line :class:`UserError`."""
    from ..scenario import yamlio

    src = str(path)
    p = Path(path)
    if not p.is_file():
        raise UserError("conditions file not found", source=src)
    data = yamlio.load_text(p.read_text(encoding="utf-8"), src)
    if not isinstance(data, dict) or not isinstance(data.get("conditions"), list) or not data["conditions"]:
        raise UserError("a conditions file maps 'conditions' to a non-empty list (and may hold 'defaults')",
                        source=src)
    defaults = data.get("defaults") or {}
    extra = set(data) - {"defaults", "conditions"}
    if not isinstance(defaults, dict) or extra:
        raise UserError(f"unknown top-level key(s) {sorted(extra)}" if extra else "'defaults' must be a mapping",
                        source=src)
    out, names = [], set()
    for i, item in enumerate(data["conditions"]):
        where = f"{src}: conditions.{i}"
        if not isinstance(item, dict) or not isinstance(item.get("name"), str) or not item["name"]:
            raise UserError("each condition is a mapping with a 'name'", source=where)
        merged = {**DEFAULTS, **defaults, **item}
        bad = set(merged) - set(CONDITION_KEYS)
        if bad:
            raise UserError(f"unknown key(s) {sorted(bad)}; expected {', '.join(CONDITION_KEYS)}", source=where)
        if item["name"] in names:
            raise UserError(f"condition {item['name']!r} is listed twice", source=where)
        names.add(item["name"])
        sets = [*(defaults.get("set") or []), *(item.get("set") or [])]
        if not all(isinstance(s, str) for s in sets):
            raise UserError("'set' lists overrides key.path=value", source=where)
        scenario = merged.get("scenario")
        if scenario is not None:
            scenario = str((p.parent / str(scenario)).resolve())
        dg = {k: merged[k] for k in ("robots", "controllers", "seeds", "duration_s", "min_start_s", "settle_s",
                                     "unconverged", "variants", "variant_scale", "variant_seed") if k in merged}
        for k in ("robots", "seeds", "controllers"):
            if k in dg and not isinstance(dg[k], list):
                dg[k] = [dg[k]]
        try:
            target = float(merged["target"])
            stride = None if merged.get("stride") is None else int(merged["stride"])
        except (TypeError, ValueError):
            raise UserError("target and stride must be numbers", source=where) from None
        out.append(HeldOut(item["name"], sets, scenario, dg, bool(merged.get("variants_only", False)), stride,
                           target))
    return out


def _config(h: HeldOut, *, seeds: list[int] | None, duration_s: float | None, controllers: list[str] | None,
            window: int, stride: int):
    from .episodes import DatagenConfig

    kw = dict(h.datagen)
    if seeds is not None:
        kw["seeds"] = seeds
    if duration_s is not None:
        kw["duration_s"] = duration_s
    if controllers is not None:
        kw["controllers"] = controllers
    try:
        return DatagenConfig(**kw, scenario=h.scenario, overrides=list(h.overrides), window=window, stride=stride)
    except TypeError as exc:
        raise UserError(f"condition {h.name!r}: {exc}", source="conditions") from None


def _whole(ds):
    """The dataset with each stream as one segment: held-out episodes need no split, so every window of the
    whole stream is scored (a 70/15/15 split would leave the last 30% of each stream to segments too short
    for a window)."""
    from ..learn.dataset import Dataset, Segment

    parts: dict[int, list] = {}
    for seg in ds.segments:
        parts.setdefault(seg.stream, []).append(seg)
    whole = [Segment(np.concatenate([s.samples for s in segs]), segs[0].label, "test", i)
             for i, segs in sorted(parts.items())]
    return Dataset(whole, ds.manifest)


def run_condition(classifier, h: HeldOut, *, seeds: list[int] | None = None, duration_s: float | None = None,
                  controllers: list[str] | None = None, stride: int | None = None,
                  on_episode: Callable[[int, str], None] | None = None,
                  cache_dir: str | Path | None = None) -> ConditionResult:
    """Simulate condition ``h``'s episodes and score ``classifier`` on every window of them.

    With ``cache_dir``, the simulated episodes are kept there and reused by a later call with the same
    episode settings (see :func:`cache_key`), so several models are scored on the same episodes for the
    cost of simulating them once.
    """
    from ..learn.evaluate import evaluate

    stride = stride or h.stride or classifier.stride
    cfg = _config(h, seeds=seeds, duration_s=duration_s, controllers=controllers, window=classifier.window,
                  stride=stride)
    ds = _whole(_episodes(cfg, cache_dir, on_episode))
    if abs(ds.sample_rate_hz - classifier.sample_rate_hz) > 0.05 * classifier.sample_rate_hz:
        raise UserError(f"condition {h.name!r} samples at {ds.sample_rate_hz:g} Hz, the model was trained at "
                        f"{classifier.sample_rate_hz:g} Hz", source="conditions")
    keep = [i for i, r in enumerate(ds.manifest["streams"]) if r.get("variant")] if h.variants_only else None
    if keep == []:
        raise UserError(f"condition {h.name!r}: no variant kept its behavior", source="conditions")
    m = evaluate(classifier, ds, "test", stride=stride, streams=keep)
    eps = ds.manifest["episodes"]
    return ConditionResult(h.name, len(eps), sum(1 for e in eps if e["kept"]), m.windows, m.accuracy, m.macro_f1,
                           h.target, m.f1, m.confusion)


def cache_key(cfg) -> str:
    """16 hex digits naming a condition's episodes: every :class:`~.episodes.DatagenConfig` field except the
    window and stride (which cut windows, not episodes)."""
    import hashlib
    from dataclasses import asdict

    fields = {k: v for k, v in asdict(cfg).items() if k not in ("window", "stride")}
    return hashlib.sha256(json.dumps(fields, sort_keys=True, default=list).encode()).hexdigest()[:16]


def _episodes(cfg, cache_dir: str | Path | None, on_episode: Callable[[int, str], None] | None):
    """The condition's episodes: simulated, or read from ``cache_dir/<cache_key>`` when there (a cached
    dataset's manifest names the code version that simulated it)."""
    from .episodes import generate

    if cache_dir is None:
        return generate(cfg, on_episode=on_episode)
    from ..learn.dataset import load_dataset, save_dataset

    where = Path(cache_dir) / cache_key(cfg)
    if (where / "manifest.json").exists():
        ds = load_dataset(where)
        if on_episode is not None:
            n = len(ds.manifest["episodes"])
            on_episode(n, f"{n} episodes from {where}")
        return ds
    ds = generate(cfg, on_episode=on_episode)
    save_dataset(ds, where)
    return ds


def episode_count(h: HeldOut, *, seeds: list[int] | None = None, duration_s: float | None = None,
                  controllers: list[str] | None = None) -> int:
    """How many episodes :func:`run_condition` simulates for ``h``."""
    return _config(h, seeds=seeds, duration_s=duration_s, controllers=controllers, window=1, stride=1).episode_count()


COLUMNS = ("condition", "episodes", "kept", "windows", "accuracy", "macro_f1", "target", "verdict")


def rows(results: list[ConditionResult]) -> list[dict[str, Any]]:
    """One flat row per condition (:data:`COLUMNS`)."""
    return [{"condition": r.name, "episodes": r.episodes, "kept": r.kept, "windows": r.windows,
             "accuracy": r.accuracy, "macro_f1": r.macro_f1, "target": r.target, "verdict": r.verdict()}
            for r in results]


def write_table(results: list[ConditionResult], path: str | Path, meta: dict[str, Any]) -> Path:
    """Write the table as CSV (``.csv``) or JSON (anything else: ``meta``, rows with per-class F1 and
    confusion)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    if p.suffix.lower() == ".csv":
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
        w.writeheader()
        w.writerows(rows(results))
        p.write_text(buf.getvalue(), encoding="utf-8")
    else:
        body = {**meta, "conditions": [{**row, "met": r.met, "f1": r.f1, "confusion": r.confusion}
                                       for row, r in zip(rows(results), results)]}
        p.write_text(json.dumps(body, indent=2) + "\n", encoding="utf-8")
    return p


__all__ = ["ConditionResult", "HeldOut", "episode_count", "load_conditions", "rows", "run_condition",
           "shipped_path", "write_table"]
