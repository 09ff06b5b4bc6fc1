"""Message statistics from the journal: the ``messages`` block of ``summary.json``, rates and latencies.

Every function takes the journal's columns (``MessageJournal.columns()``: plain numpy arrays, one entry
per event; event codes as in :mod:`syncsbc.core.message_events`), so counts, bytes, drops and latencies
come from the one record the medium wrote. "Copies" are the (message, receiver) pairs the medium
decided on; each original copy is delivered or dropped for one reason. Duplicated copies are counted
apart.

The columns used: ``t_s`` (event time, s), ``code``, ``sender``, ``bytes``, ``latency_s`` (s, NaN unless
delivered), ``dup`` (bool), ``kind_code`` (index into ``kind_names``, a tuple of message kinds).
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from ..core.message_events import DELIVER, REASONS, SEND
from .summary import MessagesBlock, load

Columns = Mapping[str, Any]  #: a journal's columns (see the module docstring)

QUANTILES = (50, 95, 99)


def _latency(values: np.ndarray) -> dict[str, float] | None:
    if values.size == 0:
        return None
    q = np.percentile(values, QUANTILES)
    out = {f"p{p}": float(v) for p, v in zip(QUANTILES, q)}
    out["mean"] = float(values.mean())
    out["max"] = float(values.max())
    return out


def _block(cols: Columns, sel: np.ndarray, duration_s: float, n_robots: int) -> dict[str, Any]:
    code, dup = cols["code"][sel], cols["dup"][sel]
    nbytes, latency = cols["bytes"][sel], cols["latency_s"][sel]
    sends = code == SEND
    orig = ~dup & ~sends
    delivered = orig & (code == DELIVER)
    dropped = {reason: int(np.count_nonzero(orig & (code == 2 + i))) for i, reason in enumerate(REASONS)}
    n_sent, n_copies, n_delivered = int(sends.sum()), int(orig.sum()), int(delivered.sum())
    per = float(duration_s) * n_robots
    return {
        "sent": n_sent,
        "copies": n_copies,
        "delivered": n_delivered,
        "dropped": dropped,
        "dropped_total": sum(dropped.values()),
        "delivery_ratio": n_delivered / n_copies if n_copies else None,
        "duplicates": {
            "delivered": int(np.count_nonzero(dup & (code == DELIVER))),
            "dropped": int(np.count_nonzero(dup & (code > DELIVER))),
        },
        "bytes": {"sent": int(nbytes[sends].sum()), "delivered": int(nbytes[delivered].sum())},
        "per_robot_per_s": {
            "sent": n_sent / per if per > 0 else None,
            "delivered": n_delivered / per if per > 0 else None,
        },
        "latency_s": _latency(latency[delivered]),
    }


def summarize(cols: Columns, duration_s: float, n_robots: int) -> dict[str, Any]:
    """The ``messages`` block of ``summary.json`` from a journal's columns: totals, drops by reason,
    bytes, rates (per robot per second over ``duration_s``), delivery latency (p50, p95, p99, mean, max;
    seconds), and the same per message kind under ``by_kind``."""
    everything = np.ones(len(cols["code"]), dtype=bool)
    out = _block(cols, everything, duration_s, n_robots)
    names = cols["kind_names"]
    out["by_kind"] = {
        names[c]: _block(cols, cols["kind_code"] == c, duration_s, n_robots)
        for c in sorted(range(len(names)), key=names.__getitem__)
    }
    return out


def messages_block(cols: Columns, duration_s: float, n_robots: int) -> MessagesBlock:
    """:func:`summarize` as the typed ``messages`` block of :class:`~syncsbc.measure.summary.Summary`."""
    return load(MessagesBlock, summarize(cols, duration_s, n_robots))


def sends(cols: Columns) -> tuple[np.ndarray, list[str], np.ndarray]:
    """Every broadcast in send order: (send times (M,) s, kinds, sizes (M,) bytes)."""
    sel = cols["code"] == SEND
    names = cols["kind_names"]
    return cols["t_s"][sel], [names[k] for k in cols["kind_code"][sel].tolist()], cols["bytes"][sel]


def send_senders(cols: Columns) -> np.ndarray:
    """The sending robot of every broadcast, in send order (as :func:`sends`)."""
    return cols["sender"][cols["code"] == SEND]


def rate_series(cols: Columns, duration_s: float, bin_s: float = 1.0) -> dict[str, np.ndarray]:
    """Messages per second over time, for plots: bin start times (s) and sent / delivered / dropped rates."""
    if bin_s <= 0:
        raise ValueError("bin_s must be positive")
    edges = np.arange(0.0, float(duration_s) + bin_s, bin_s)
    t, code, dup = cols["t_s"], cols["code"], cols["dup"]

    def rate(sel: np.ndarray) -> np.ndarray:
        return np.histogram(t[sel], bins=edges)[0] / bin_s

    return {
        "t_s": edges[:-1],
        "sent": rate(code == SEND),
        "delivered": rate(~dup & (code == DELIVER)),
        "dropped": rate(~dup & (code > DELIVER)),
    }


def delivery_latencies(cols: Columns, kind: str | None = None) -> np.ndarray:
    """Latency of every original delivered copy (optionally of one message kind), seconds, in journal order."""
    sel = ~cols["dup"] & (cols["code"] == DELIVER)
    if kind is not None:
        names = cols["kind_names"]
        sel &= cols["kind_code"] == (names.index(kind) if kind in names else -1)
    return cols["latency_s"][sel]
