"""Training conditions of a classifier, and where a scenario lies outside them.

A model's conditions come from its model card: for ``builtin``, ``weights/tcn-default.json``
(``trained_on.datagen``: the ``syncsbc datagen`` settings of its training data); for a checkpoint
``X.safetensors`` (or ``.pt``), a card ``X.json`` beside it in the same layout when there is one, else the
checkpoint header (its dataset's conditions, else its swarm sizes, and its window). A card or header that
holds ``conditions`` (the spans of swarm size and arena sides the training episodes covered, which
``syncsbc datagen`` records per episode and ``syncsbc train`` copies into the card it writes beside the
checkpoint) gives the ranges from the data; an older card's datagen settings give the swarm sizes
(``robots``), the window (samples) and the arena: the datagen base scenario (the built-in defaults when
none) with its overrides, sized for each swarm size.

:func:`out_of_distribution` lists, one phrase each, the conditions of a scenario outside those ranges;
``syncsbc run`` prints them in one line before the run and summary.json records them
(``out_of_distribution``). Reading the bundled card needs no torch.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..scenario import Scenario

#: The bundled model's card.
BUILTIN_CARD = Path(__file__).parent / "weights" / "tcn-default.json"
_EPS = 1e-9


@dataclass(frozen=True)
class TrainingRanges:
    """Closed ranges the training data covered; None where the card does not say."""

    source: str  #: the card (or checkpoint) they were read from
    robots: tuple[int, int] | None = None
    window: tuple[int, int] | None = None  #: samples
    arena_w_m: tuple[float, float] | None = None
    arena_h_m: tuple[float, float] | None = None


def _span(values: list[float]) -> tuple[Any, Any] | None:
    return (min(values), max(values)) if values else None


def _num_span(values: list[Any]) -> list[Any] | None:
    vals = [v for v in values if v is not None]
    return [min(vals), max(vals)] if vals else None


def conditions_of(records: list[dict[str, Any]]) -> dict[str, Any]:
    """The spans a set of episode (or stream) records covers: ``robots``, ``arena_w_m``, ``arena_h_m`` (metres),
    ``aspect`` (width / height), ``noise_frac`` as [low, high] and ``placement`` as the sorted kinds; None
    where no record says."""
    w = [r.get("arena_w_m") for r in records]
    h = [r.get("arena_h_m") for r in records]
    aspect = [a / b if a is not None and b else None for a, b in zip(w, h)]
    kinds = sorted({str(r["placement"]) for r in records if r.get("placement") is not None})
    return {"robots": _num_span([r.get("n_robots") for r in records]), "arena_w_m": _num_span(w),
            "arena_h_m": _num_span(h), "aspect": _num_span(aspect), "placement": kinds or None,
            "noise_frac": _num_span([r.get("noise_frac") for r in records])}


def dataset_conditions(manifest: dict[str, Any], streams: list[int] | None = None) -> dict[str, Any] | None:
    """The conditions the streams ``streams`` (None: all) of a dataset manifest cover, from their records;
    None for a dataset whose records carry no condition (written before they were recorded)."""
    recs = manifest.get("streams") or []
    recs = recs if streams is None else [recs[i] for i in streams]
    if not recs or not all("arena_w_m" in r for r in recs):
        return None
    return conditions_of(recs)


def write_card(checkpoint: str | Path, manifest: dict[str, Any], window: int,
               streams: list[int] | None = None) -> Path | None:
    """Write the model card ``X.json`` beside checkpoint ``X.*``: the training data's datagen settings, the
    conditions its streams cover, the model's window (samples) and the code version, in the bundled card's
    layout; None (nothing written) when the dataset records no conditions."""
    conditions = dataset_conditions(manifest, streams)
    if conditions is None or not isinstance(manifest.get("datagen"), dict):
        return None
    path = Path(checkpoint).with_suffix(".json")
    card = {"model": Path(checkpoint).name,
            "trained_on": {"datagen": manifest["datagen"], "conditions": conditions, "window": int(window),
                           "code_version": manifest.get("code_version")}}
    path.write_text(json.dumps(card, indent=2) + "\n", encoding="utf-8")
    return path


def _pair(value: Any, cast=float) -> tuple[Any, Any] | None:
    return (cast(value[0]), cast(value[1])) if isinstance(value, (list, tuple)) and len(value) == 2 else None


def ranges_from_conditions(conditions: dict[str, Any], window: int | None, source: str) -> TrainingRanges:
    """Ranges from recorded ``conditions`` (:func:`conditions_of`) and the window (samples)."""
    return TrainingRanges(source, _pair(conditions.get("robots"), int), (window, window) if window else None,
                          _pair(conditions.get("arena_w_m")), _pair(conditions.get("arena_h_m")))


def ranges_from_datagen(datagen: dict[str, Any], source: str) -> TrainingRanges:
    """Ranges of one ``datagen`` record (a dataset manifest's or a model card's ``trained_on.datagen``)."""
    from ..scenario import load_scenario

    robots = [int(n) for n in datagen.get("robots") or []]
    window = [int(datagen["window"])] if datagen.get("window") else []
    widths, heights = [], []
    base = datagen.get("scenario")
    if base is None or Path(base).is_file():
        for n in robots:
            try:
                sc = load_scenario(base, overrides=[*datagen.get("overrides", []), f"robots.count={n}"])
            except Exception:  # a base scenario that no longer loads: the arena is not known
                widths, heights = [], []
                break
            w, h = sc.arena.size_for(n)
            widths.append(w)
            heights.append(h)
    return TrainingRanges(source, _span(robots), _span(window), _span(widths), _span(heights))


def training_ranges(model: str, header: dict[str, Any] | None = None) -> TrainingRanges | None:
    """The training ranges of ``classifier.model`` (``builtin`` or a checkpoint path); ``header`` is the
    loaded checkpoint's, used when no card is found. None for the oracle or when nothing is recorded."""
    if model == "oracle":
        return None
    card = BUILTIN_CARD if model == "builtin" else Path(model).with_suffix(".json")
    if card.is_file():
        try:
            trained_on = json.loads(card.read_text(encoding="utf-8"))["trained_on"]
            datagen = trained_on["datagen"]
        except (ValueError, KeyError, TypeError):
            trained_on, datagen = {}, None
        source = "the bundled model card" if model == "builtin" else str(card)
        conditions = trained_on.get("conditions") if isinstance(trained_on, dict) else None
        if isinstance(conditions, dict) and isinstance(datagen, dict):
            return ranges_from_conditions(conditions, trained_on.get("window", datagen.get("window")), source)
        if isinstance(datagen, dict):
            return ranges_from_datagen(datagen, source)
    if header is None:
        return None
    info = (header.get("training") or {}).get("dataset_info") or {}
    if isinstance(info.get("conditions"), dict):
        return ranges_from_conditions(info["conditions"], int(header["window"]) if header.get("window") else None,
                                      str(model))
    robots = [int(n) for n in info.get("robots") or []]
    window = int(header["window"]) if header.get("window") else None
    if not robots and window is None:
        return None
    return TrainingRanges(str(model), _span(robots), (window, window) if window else None)


def _outside(value: float, span: tuple[float, float] | None) -> bool:
    return span is not None and not (span[0] - _EPS <= value <= span[1] + _EPS)


def _fmt(span: tuple[float, float], unit: str = "") -> str:
    lo, hi = span
    return f"{lo:g}{unit}" if abs(hi - lo) <= _EPS else f"{lo:g}-{hi:g}{unit}"


def out_of_distribution(scenario: Scenario, ranges: TrainingRanges | None, window: int | None = None) -> list[str]:
    """One phrase per condition of ``scenario`` outside ``ranges`` (arena, swarm size, window; [] when
    inside or unknown). ``window``: the window the run classifies (default: the scenario's, if set)."""
    if ranges is None:
        return []
    n = scenario.robots.count
    out = []
    w, h = scenario.arena.size_for(n)
    if _outside(w, ranges.arena_w_m) or _outside(h, ranges.arena_h_m):
        trained = f"{_fmt(ranges.arena_w_m)} x {_fmt(ranges.arena_h_m)} m"
        out.append(f"arena {w:.3g} x {h:.3g} m (trained on {trained})")
    if _outside(n, ranges.robots):
        out.append(f"{n} robots (trained on {_fmt(ranges.robots)})")
    win = window if window is not None else scenario.classifier.window
    if win is not None and _outside(win, ranges.window):
        out.append(f"window {win} samples (trained on {_fmt(ranges.window)})")
    return out


def check_scenario(scenario: Scenario) -> tuple[TrainingRanges | None, list[str]]:
    """The training ranges of the classifier ``scenario`` runs and the conditions outside them; (None, [])
    for a physics-only run or the oracle. A checkpoint without a card beside it is read for its header
    (once per process: the run loads the same cached checkpoint)."""
    protocol = getattr(scenario, "protocol", None)
    model = scenario.classifier.model
    if protocol is None or str(protocol.stack).lower() == "none" or model == "oracle":
        return None, []
    header = None
    if model != "builtin" and not Path(model).with_suffix(".json").is_file():
        from .inference import load_classifier

        header = load_classifier(model).checkpoint.header
    ranges = training_ranges(model, header)
    return ranges, out_of_distribution(scenario, ranges)


def warning_line(reasons: list[str], ranges: TrainingRanges) -> str:
    """The one line ``syncsbc run`` prints for a scenario outside its classifier's training conditions."""
    return (f"the scenario lies outside the classifier's training conditions ({ranges.source}): "
            f"{'; '.join(reasons)}; its accuracy there is not known")
