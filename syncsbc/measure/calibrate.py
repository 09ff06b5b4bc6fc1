"""Fitting convergence bands from run directories (``syncsbc calibrate``).

An *episode* is one behavior segment of one run (summary.json ``segments``; the whole run when there
are none) with its metric samples. Two fits:

- **tail** (no annotations): per behavior, pool the stabilized tail (the last ``tail_frac`` of each
  episode) and take the central ``coverage`` quantile range of each metric, padded on both sides by
  ``margin`` times the largest of its width, its median and a tenth of the metric's typical magnitude
  (90th percentile over all samples of all episodes), so a tail near 0 still gets room. A side is kept only if it rejects at least ``min_reject`` of the other
  behaviors' tail samples (it tells this behavior apart); otherwise it is left open. The hold time is
  given (default 5 s).
- **annotations** (a CSV ``run,stabilized_s`` of human-annotated stabilization times): start from the
  tail fit and, per behavior, choose each band edge from candidates (quantiles of the samples after the
  annotated times, widened by several margins, or open) and the hold time from a grid, by coordinate
  descent, to minimise the mean |t_GT - annotation| over the annotated episodes (an episode where the
  bands never establish convergence costs its whole length). A change is taken only if it lowers that
  mean by more than ``MIN_GAIN_S``, and among equals the wider band, so few annotations do not buy
  needless edges.

Signed metrics (angular momentum, group rotation: their sign is the turning direction) are fitted on
their magnitude. Deterministic: no random numbers.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import numpy as np

from ..errors import UserError
from .bands import Band, Bands, BehaviorBands
from .convergence import first_hold
from .metrics import METRIC_NAMES

#: The metrics the paper calibrates (scatter, radial variance, average speed).
PAPER_METRICS = ("scatter", "radial_variance", "average_speed")
SIGNED_METRICS = frozenset({"angular_momentum", "group_rotation"})
HOLD_GRID_S = (0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 8.0, 10.0, 15.0, 20.0)
EDGE_QUANTILES = (0.0, 0.01, 0.02, 0.05, 0.1, 0.2)
EDGE_MARGINS = (0.0, 0.1, 0.25, 0.5, 1.0)
#: Smallest drop of the mean |t_GT - annotation| that justifies changing a band edge or the hold, seconds.
MIN_GAIN_S = 0.25


@dataclass
class Episode:
    """One behavior segment of one run: samples time_s (s) and metrics with start_s <= t (< end_s)."""

    run: str
    segment: int
    behavior: str
    start_s: float
    end_s: float
    time_s: np.ndarray
    metrics: dict[str, np.ndarray]
    annotation_s: float | None = None

    @property
    def label(self) -> str:
        return self.run if self.segment == 0 else f"{self.run}#{self.segment}"

    def tail(self, tail_frac: float) -> np.ndarray:
        """Mask of the samples in the last tail_frac of the episode."""
        return self.time_s >= self.end_s - tail_frac * (self.end_s - self.start_s)

    def value(self, metric: str) -> np.ndarray:
        """The metric as fitted: its magnitude for signed metrics."""
        x = self.metrics[metric]
        return np.abs(x) if metric in SIGNED_METRICS else x


def episodes_from_runs(runs: Iterable) -> list[Episode]:
    """Episodes of RunDir objects, one per segment with a behavior label."""
    out = []
    for run in runs:
        m = run.metrics
        t = m["time_s"]
        segs = run.segments
        for i, seg in enumerate(segs):
            behavior = seg.get("behavior")
            if behavior is None:
                continue
            start = float(seg.get("start_s") or 0.0)
            end = seg.get("end_s")
            end = float(end) if end is not None else float(t[-1]) if len(t) else start
            last = i == len(segs) - 1
            sel = (t >= start) & ((t <= end) if last else (t < end))
            if not sel.any():
                continue
            out.append(Episode(run=run.name, segment=i, behavior=behavior, start_s=start, end_s=end, time_s=t[sel],
                               metrics={k: m[k][sel] for k in METRIC_NAMES}))
    return out


def read_annotations(path: str | Path) -> list[tuple[str, float]]:
    """Rows (run, stabilized_s) of an annotation CSV with header ``run,stabilized_s``."""
    p = Path(path)
    if not p.is_file():
        raise UserError("annotations file not found", source=str(p))
    with open(p, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        fields = [f.strip() for f in (reader.fieldnames or [])]
        if "run" not in fields or "stabilized_s" not in fields:
            raise UserError(f"expected a header run,stabilized_s; got {','.join(fields) or 'nothing'}", source=str(p))
        rows = []
        for line, row in enumerate(reader, start=2):
            row = {k.strip(): (v or "").strip() for k, v in row.items() if k is not None}
            try:
                t = float(row["stabilized_s"])
            except ValueError:
                raise UserError(f"line {line}, column stabilized_s: expected seconds, got {row['stabilized_s']!r}",
                                source=str(p)) from None
            if not math.isfinite(t) or t < 0:
                raise UserError(f"line {line}, column stabilized_s: expected seconds >= 0, got {t}", source=str(p))
            if not row["run"]:
                raise UserError(f"line {line}, column run: empty", source=str(p))
            rows.append((row["run"], t))
    if not rows:
        raise UserError("no annotations", source=str(p))
    return rows


def attach_annotations(episodes: list[Episode], rows: Sequence[tuple[str, float]], run_paths: Mapping[str, Path],
                       source: str = "annotations") -> None:
    """Give each annotation to the episode of its run whose time span contains it.

    ``run`` in a row is matched against each run's directory name or path (as given, or resolved)."""
    by_key: dict[str, str] = {}
    for name, path in run_paths.items():
        for key in {name, str(path), str(path.resolve()), str(path).rstrip("/")}:
            by_key[key] = name
    for key, t in rows:
        name = by_key.get(key) or by_key.get(str(Path(key).resolve()))
        if name is None:
            raise UserError(f"annotated run {key!r} is not among the run directories given", source=source)
        mine = [e for e in episodes if e.run == name]
        hit = [e for e in mine if e.start_s <= t <= e.end_s]
        if not hit:
            raise UserError(f"run {key!r}: {t} s is outside every labelled segment of that run", source=source)
        ep = hit[-1] if len(hit) > 1 and hit[-1].start_s == t else hit[0]
        if ep.annotation_s is not None:
            raise UserError(f"run {key!r}: two annotations for segment {ep.segment}", source=source)
        ep.annotation_s = t


# ------------------------------------------------------------------ tail fit


def _quantile_band(x: np.ndarray, coverage: float, margin: float, scale: float) -> tuple[float, float]:
    """Central ``coverage`` quantile range, padded on each side by margin x max(its width, |median|, scale/10)."""
    q = (1.0 - coverage) / 2.0
    lo, med, hi = np.quantile(x, [q, 0.5, 1.0 - q])
    pad = margin * max(hi - lo, abs(med), 0.1 * scale, 1e-12)
    return float(lo - pad), float(hi + pad)


def fit_tail_bands(
    episodes: Sequence[Episode],
    metrics: Sequence[str] = PAPER_METRICS,
    *,
    tail_frac: float = 0.5,
    coverage: float = 0.98,
    margin: float = 0.25,
    min_reject: float = 0.05,
    hold_s: float = 5.0,
) -> dict[str, BehaviorBands]:
    """Bands per behavior from the stabilized tails of the episodes (see the module docstring)."""
    if not 0 < tail_frac <= 1 or not 0 < coverage <= 1 or margin < 0 or hold_s < 0:
        raise UserError("need 0 < tail_frac <= 1, 0 < coverage <= 1, margin >= 0 and hold_s >= 0")
    unknown = [m for m in metrics if m not in METRIC_NAMES]
    if unknown or not metrics:
        raise UserError(f"unknown metric(s) {unknown}; choose from {', '.join(METRIC_NAMES)}")
    tails: dict[str, dict[str, np.ndarray]] = {}
    for b in sorted({e.behavior for e in episodes}):
        eps = [e for e in episodes if e.behavior == b]
        tails[b] = {m: np.concatenate([e.value(m)[e.tail(tail_frac)] for e in eps]) for m in metrics}
    # A metric's typical magnitude over everything seen (transients included): the 90th percentile.
    scale = {m: float(np.nanquantile(np.concatenate([e.value(m) for e in episodes]), 0.9)) for m in metrics}
    out = {}
    for b, own in tails.items():
        others = {m: np.concatenate([tails[o][m] for o in tails if o != b] or [np.zeros(0)]) for m in metrics}
        bands: dict[str, Band] = {}
        best: tuple[float, str, str, float] | None = None  # (rejected fraction, metric, side, edge)
        for m in metrics:
            x = own[m][np.isfinite(own[m])]
            if not len(x):
                continue
            lo, hi = _quantile_band(x, coverage, margin, scale[m])
            if lo <= 0:  # every fitted value is >= 0 (signed metrics by magnitude): such an edge rejects nothing
                lo = -math.inf
            neg = others[m]
            keep_lo = keep_hi = True
            if len(neg):
                rej_lo, rej_hi = float(np.mean(neg < lo)), float(np.mean(neg > hi))
                keep_lo, keep_hi = rej_lo >= min_reject, rej_hi >= min_reject
                for frac, side, edge in ((rej_lo, "lo", lo), (rej_hi, "hi", hi)):
                    if math.isfinite(edge) and (best is None or frac > best[0]):
                        best = (frac, m, side, edge)
            band = Band(lo=lo if keep_lo else -math.inf, hi=hi if keep_hi else math.inf, abs=m in SIGNED_METRICS)
            if math.isfinite(band.lo) or math.isfinite(band.hi):
                bands[m] = band
        if not bands:
            if best is None:
                raise UserError(f"no finite metric samples to fit behavior {b!r}")
            _, m, side, edge = best
            bands[m] = Band(lo=edge, abs=m in SIGNED_METRICS) if side == "lo" else Band(hi=edge, abs=m in SIGNED_METRICS)
        out[b] = BehaviorBands(bands=bands, hold_s=float(hold_s))
    return out


# ------------------------------------------------------------------ annotation fit


def episode_t_gt(ep: Episode, bb: BehaviorBands) -> float | None:
    """t_GT of one episode under bands bb, seconds."""
    return first_hold(ep.time_s, np.asarray(bb.inside(ep.metrics), dtype=bool), bb.hold_s)


def annotation_cost(eps: Sequence[Episode], bb: BehaviorBands) -> float:
    """Mean |t_GT - annotation| in seconds over annotated episodes; a miss costs the episode's length."""
    costs = []
    for e in eps:
        t = episode_t_gt(e, bb)
        costs.append(e.end_s - e.start_s if t is None else abs(t - e.annotation_s))
    return float(np.mean(costs)) if costs else 0.0


def _edge_candidates(x: np.ndarray, side: str) -> list[float]:
    x = x[np.isfinite(x)]
    if not len(x):
        return [-math.inf if side == "lo" else math.inf]
    spread = float(np.quantile(x, 0.95) - np.quantile(x, 0.05)) or max(abs(float(np.median(x))), 1e-9)
    out = {-math.inf if side == "lo" else math.inf}
    for q in EDGE_QUANTILES:
        base = float(np.quantile(x, q if side == "lo" else 1.0 - q))
        for mg in EDGE_MARGINS:
            out.add(base - mg * spread if side == "lo" else base + mg * spread)
    # Wider edges first, so that ties keep the more tolerant band.
    return sorted(out) if side == "lo" else sorted(out, reverse=True)


def _set_edge(bb: BehaviorBands, metric: str, side: str, edge: float) -> BehaviorBands | None:
    band = bb.bands.get(metric, Band(abs=metric in SIGNED_METRICS))
    lo, hi = (edge, band.hi) if side == "lo" else (band.lo, edge)
    if lo > hi:
        return None
    bands = dict(bb.bands)
    if math.isinf(lo) and math.isinf(hi):
        bands.pop(metric, None)
        if not bands:
            return None
    else:
        bands[metric] = Band(lo=lo, hi=hi, abs=band.abs)
    return BehaviorBands(bands=bands, hold_s=bb.hold_s)


def fit_annotated(
    start: BehaviorBands,
    eps: Sequence[Episode],
    metrics: Sequence[str],
    *,
    hold_s: float | None = None,
    max_sweeps: int = 20,
) -> tuple[BehaviorBands, float]:
    """Coordinate descent from ``start`` over band edges (and the hold time unless hold_s is given)."""
    annotated = [e for e in eps if e.annotation_s is not None]
    stable = {m: np.concatenate([e.value(m)[e.time_s >= e.annotation_s] for e in annotated]) for m in metrics}
    cands = {(m, side): _edge_candidates(stable[m], side) for m in metrics for side in ("lo", "hi")}
    bb = start if hold_s is None else BehaviorBands(bands=start.bands, hold_s=float(hold_s))
    cost = annotation_cost(annotated, bb)
    for _ in range(max_sweeps):
        improved = False
        for (m, side), edges in cands.items():
            for edge in edges:
                trial = _set_edge(bb, m, side, edge)
                if trial is None:
                    continue
                c = annotation_cost(annotated, trial)
                if c < cost - MIN_GAIN_S:
                    bb, cost, improved = trial, c, True
        if hold_s is None:
            for h in HOLD_GRID_S:
                trial = BehaviorBands(bands=bb.bands, hold_s=h)
                c = annotation_cost(annotated, trial)
                if c < cost - MIN_GAIN_S:
                    bb, cost, improved = trial, c, True
        if not improved:
            break
    return bb, cost


# ------------------------------------------------------------------ the whole calibration


def _rounded(bb: BehaviorBands, digits: int = 4) -> BehaviorBands:
    """Band edges rounded to ``digits`` significant digits, outward (a band never shrinks)."""

    def out(x: float, up: bool) -> float:
        if not math.isfinite(x) or x == 0:
            return x
        step = 10.0 ** (math.floor(math.log10(abs(x))) - digits + 1)
        return float(f"{(math.ceil(x / step) if up else math.floor(x / step)) * step:.{digits}g}")

    bands = {m: Band(lo=out(b.lo, False), hi=out(b.hi, True), abs=b.abs) for m, b in bb.bands.items()}
    return BehaviorBands(bands=bands, hold_s=bb.hold_s)



def calibrate(
    episodes: list[Episode],
    metrics: Sequence[str] = PAPER_METRICS,
    *,
    tail_frac: float = 0.5,
    coverage: float = 0.98,
    margin: float = 0.25,
    hold_s: float | None = None,
    base: Bands | None = None,
    runs: Sequence[str] = (),
) -> Bands:
    """Bands fitted to the episodes (annotated ones refine their behavior's fit); behaviors without
    episodes are copied from ``base``. ``runs`` (names) are recorded as provenance."""
    if not episodes:
        raise UserError("no labelled episodes: the run directories have no segment with a behavior")
    tail = fit_tail_bands(episodes, metrics, tail_frac=tail_frac, coverage=coverage, margin=margin,
                          hold_s=5.0 if hold_s is None else hold_s)
    behaviors: dict[str, BehaviorBands] = dict(base.behaviors) if base is not None else {}
    costs = {}
    for b, bb in tail.items():
        eps = [e for e in episodes if e.behavior == b]
        bb = _rounded(bb)
        if any(e.annotation_s is not None for e in eps):
            bb = _rounded(fit_annotated(bb, eps, metrics, hold_s=hold_s)[0])
            costs[b] = annotation_cost([e for e in eps if e.annotation_s is not None], bb)
        behaviors[b] = bb
    n_ann = sum(e.annotation_s is not None for e in episodes)
    fit = {
        "method": "annotations" if n_ann else "stabilized tail",
        "runs": list(runs),
        "episodes": len(episodes),
        "annotated_episodes": n_ann,
        "metrics": list(metrics),
        "tail_frac": tail_frac,
        "coverage": coverage,
        "margin": margin,
        "fitted_behaviors": sorted(tail),
    }
    if costs:
        fit["mean_abs_error_s"] = {b: round(c, 4) for b, c in sorted(costs.items())}
    if base is not None:
        copied = sorted(set(base.behaviors) - set(tail))
        if copied:
            fit["copied_from_base"] = copied
    notes = f"Fitted by syncsbc calibrate from {len(episodes)} episode(s) of {len(set(e.run for e in episodes))} run(s)."
    return Bands(behaviors=behaviors, notes=notes, fit=fit)


@dataclass(frozen=True)
class EpisodeReport:
    """One row of the calibration report: t_GT under the fitted bands vs the annotation, seconds."""

    episode: str
    behavior: str
    t_gt_s: float | None
    annotation_s: float | None

    @property
    def error_s(self) -> float | None:
        if self.t_gt_s is None or self.annotation_s is None:
            return None
        return self.t_gt_s - self.annotation_s


def report(bands: Bands, episodes: Sequence[Episode]) -> list[EpisodeReport]:
    """t_GT of every episode under ``bands`` next to its annotation (if any)."""
    rows = []
    for e in episodes:
        t = episode_t_gt(e, bands[e.behavior]) if e.behavior in bands else None
        rows.append(EpisodeReport(e.label, e.behavior, t, e.annotation_s))
    return rows
