"""Statistics over an experiment's runs: mean and standard error, grouping by the varied parameters."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Iterable

import numpy as np


@dataclass(frozen=True)
class Stat:
    """Mean and standard error (s.d. / sqrt(n), 0 for n = 1) of the finite values; n counts them."""

    mean: float
    se: float
    n: int

    def fmt(self, digits: int = 2) -> str:
        if self.n == 0:
            return "n/a"
        return f"{self.mean:.{digits}f} ± {self.se:.{digits}f}" if self.n > 1 else f"{self.mean:.{digits}f}"


EMPTY = Stat(float("nan"), float("nan"), 0)


def mean_se(values: Iterable[float | None]) -> Stat:
    """:class:`Stat` of the finite entries of ``values``."""
    x = np.asarray([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if len(x) == 0:
        return EMPTY
    se = float(x.std(ddof=1) / math.sqrt(len(x))) if len(x) > 1 else 0.0
    return Stat(float(x.mean()), se, len(x))


def group_key(params: dict[str, Any], keys: list[str]) -> tuple:
    """A run's values of the varied ``keys`` (seeds pooled); mappings as sorted tuples, nested ones too
    (a protocol section holds a mapping per component), lists as tuples."""
    return tuple(_hashable(params.get(k)) for k in keys)


def _hashable(value: Any) -> Any:
    if isinstance(value, dict):
        return tuple(sorted((k, _hashable(v)) for k, v in value.items()))
    if isinstance(value, list):
        return tuple(_hashable(v) for v in value)
    return value


def label(value: Any) -> str:
    """A short cell text for a parameter value (a latency mapping by its mean or delay, in ms)."""
    if isinstance(value, tuple):
        d = dict(value)
        if "stack" in d:
            return str(d["stack"]) + (f" ({d['rules']})" if d.get("rules", "ours") != "ours" else "")
        if "mean_s" in d or "delay_s" in d:
            return f"{1000 * d.get('mean_s', d.get('delay_s', 0.0)):g} ms"
        return ", ".join(f"{k}={v}" for k, v in value)
    return str(value)


def table(runs: list, keys: list[str], measures: dict[str, Callable[[Any], float]]) -> dict[tuple, dict[str, Stat]]:
    """{group: {measure id: Stat}} over runs (anything with ``params``) grouped by ``keys``, groups in
    first-seen order."""
    groups: dict[tuple, list] = {}
    for run in runs:
        groups.setdefault(group_key(run.params, keys), []).append(run)
    return {g: {name: mean_se(fn(r) for r in rs) for name, fn in measures.items()} for g, rs in groups.items()}


def pooled(runs: list, fn: Callable[[Any], float], **where: Any) -> Stat:
    """Stat of ``fn`` over the runs whose params match ``where`` (a key's dots written as ``__``)."""
    sel = [r for r in runs if all(r.params.get(k.replace("__", ".")) == v for k, v in where.items())]
    return mean_se(fn(r) for r in sel)
