"""Two run directories side by side: a simulated run and its live run, or any two runs of one scenario.

:func:`compare_runs` reads each directory's summary.json (and beliefs.csv for the final synchronized
beliefs) and returns one :class:`Row` per quantity: Δ (s), the conclusion times (earliest, median and
latest t* and the convergence time, s), robots concluded, the final synchronized belief, messages
sent and messages until convergence, in total and by kind, the delivery ratio and the latency
percentiles (p50, p95, p99, s), each with B - A and, for numbers, (B - A) / A.
"""

from __future__ import annotations

import csv
import json
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import UserError
from ..measure.summary import Summary


@dataclass
class Row:
    """One quantity: its name, unit, the values in A and B, and their difference (None when not numeric)."""

    name: str
    unit: str
    a: Any
    b: Any

    @property
    def diff(self) -> float | None:
        if isinstance(self.a, (int, float)) and isinstance(self.b, (int, float)):
            return float(self.b) - float(self.a)
        return None

    @property
    def rel(self) -> float | None:
        """(B - A) / |A|, None when A is 0 or a value is not a number."""
        d = self.diff
        return None if d is None or not self.a else d / abs(float(self.a))

    @property
    def same(self) -> bool:
        return self.a == self.b

    def to_json(self) -> dict:
        return {"name": self.name, "unit": self.unit, "a": self.a, "b": self.b, "diff": self.diff, "rel": self.rel}


def _summary(run: Path) -> Summary:
    path = Path(run) / "summary.json"
    if not path.is_file():
        raise UserError("not a run directory: summary.json is missing", source=str(run))
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise UserError(f"cannot read: {exc}", source=str(path)) from None
    return Summary.from_json(data, source=str(path))


def final_sync(run: Path) -> str:
    """The robots' synchronized beliefs at the end of the run, e.g. 'aggregation x8' ('none': no class)."""
    path = Path(run) / "beliefs.csv"
    if not path.is_file():
        return "no beliefs.csv"
    last: dict[str, list[str]] = {}
    with path.open(newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        header = next(reader, [])
        s_cols = [(k, h[2:]) for k, h in enumerate(header) if h.startswith("s_")]
        robot = header.index("robot") if "robot" in header else 1
        for row in reader:
            last[row[robot]] = row
    held = Counter()
    for row in last.values():
        on = [name for k, name in s_cols if float(row[k]) >= 0.5]
        held[on[0] if len(on) == 1 else "none"] += 1
    return ", ".join(f"{c} x{k}" for c, k in sorted(held.items())) or "none"


def _stats(values: list | None) -> tuple[float | None, float | None, float | None]:
    xs = [float(v) for v in (values or []) if v is not None]
    if not xs:
        return None, None, None
    return min(xs), float(np.median(xs)), max(xs)


def compare_runs(a: str | Path, b: str | Path) -> list[Row]:
    """The rows comparing run directory ``a`` with ``b`` (see the module docstring)."""
    sa, sb = _summary(Path(a)), _summary(Path(b))
    rows: list[Row] = []
    ya, yb = sa.sync, sb.sync
    if ya is not None or yb is not None:
        get = lambda blk, name: None if blk is None else getattr(blk, name)  # noqa: E731
        rows.append(Row("delta", "s", get(ya, "delta_s"), get(yb, "delta_s")))
        for label, k in (("t* earliest", 0), ("t* median", 1), ("t* latest", 2)):
            rows.append(Row(label, "s", _stats(get(ya, "t_star"))[k], _stats(get(yb, "t_star"))[k]))
        rows.append(Row("t_b median", "s", _stats(get(ya, "t_b"))[1], _stats(get(yb, "t_b"))[1]))
        rows.append(Row("convergence", "s", get(ya, "convergence_s"), get(yb, "convergence_s")))
        rows.append(Row("concluded", "robots", get(ya, "concluded"), get(yb, "concluded")))
    rows.append(Row("final s", "", final_sync(Path(a)), final_sync(Path(b))))
    until_a = (ya.messages_until_convergence if ya is not None else None) or {}
    until_b = (yb.messages_until_convergence if yb is not None else None) or {}
    ma, mb = sa.messages, sb.messages
    if ma is not None or mb is not None:
        rows.append(Row("messages sent", "", ma.sent if ma else None, mb.sent if mb else None))
        if until_a or until_b:
            rows.append(Row("until convergence", "messages", sum(until_a.values()), sum(until_b.values())))
        kinds = sorted(set((ma.by_kind if ma else {}) | (mb.by_kind if mb else {})))
        for kind in kinds:
            ka, kb = (ma.by_kind.get(kind) if ma else None), (mb.by_kind.get(kind) if mb else None)
            rows.append(Row(f"{kind} sent", "messages", ka.sent if ka else 0, kb.sent if kb else 0))
            if until_a or until_b:
                rows.append(Row(f"{kind} until convergence", "messages", until_a.get(kind, 0), until_b.get(kind, 0)))
        rows.append(Row("delivery ratio", "", ma.delivery_ratio if ma else None, mb.delivery_ratio if mb else None))
        for q in ("p50", "p95", "p99"):
            la = getattr(ma.latency_s, q) if ma and ma.latency_s else None
            lb = getattr(mb.latency_s, q) if mb and mb.latency_s else None
            rows.append(Row(f"latency {q}", "s", la, lb))
    return rows


def row_map(rows: list[Row]) -> dict[str, Row]:
    return {r.name: r for r in rows}
