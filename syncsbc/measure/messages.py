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

from array import array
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


#: The counts a block is made of, per message kind (see ``_counts``).
_FIELDS = ("sent", "copies", "delivered", *REASONS, "dup_delivered", "dup_dropped", "bytes_sent", "bytes_delivered")


def _counts(code: np.ndarray, dup: np.ndarray, nbytes: np.ndarray) -> list[int]:
    """The ``_FIELDS`` counts of some rows (event codes, duplicate flags, sizes in bytes)."""
    sends = code == SEND
    orig = ~dup & ~sends
    delivered = orig & (code == DELIVER)
    return [
        int(sends.sum()), int(orig.sum()), int(delivered.sum()),
        *(int(np.count_nonzero(orig & (code == 2 + i))) for i in range(len(REASONS))),
        int(np.count_nonzero(dup & (code == DELIVER))), int(np.count_nonzero(dup & (code > DELIVER))),
        int(nbytes[sends].sum()), int(nbytes[delivered].sum()),
    ]


def _block(counts: list[int], latency: np.ndarray, duration_s: float, n_robots: int) -> dict[str, Any]:
    """One block of the summary from its ``_FIELDS`` counts and its delivered copies' latencies (s)."""
    c = dict(zip(_FIELDS, counts))
    dropped = {reason: c[reason] for reason in REASONS}
    n_sent, n_copies, n_delivered = c["sent"], c["copies"], c["delivered"]
    per = float(duration_s) * n_robots
    return {
        "sent": n_sent,
        "copies": n_copies,
        "delivered": n_delivered,
        "dropped": dropped,
        "dropped_total": sum(dropped.values()),
        "delivery_ratio": n_delivered / n_copies if n_copies else None,
        "duplicates": {"delivered": c["dup_delivered"], "dropped": c["dup_dropped"]},
        "bytes": {"sent": c["bytes_sent"], "delivered": c["bytes_delivered"]},
        "per_robot_per_s": {
            "sent": n_sent / per if per > 0 else None,
            "delivered": n_delivered / per if per > 0 else None,
        },
        "latency_s": _latency(latency),
    }


class MessageTally:
    """The ``messages`` block built from a journal's columns fed in pieces (``add``, any split of the
    rows, in journal order): per message kind its counts, and the latency of every original delivered
    copy (8 bytes and a kind code each, the one thing held per row). ``summary`` equals
    :func:`summarize` of all the rows at once."""

    def __init__(self) -> None:
        self._counts: dict[int, list[int]] = {}  # kind code -> _FIELDS counts
        self._latency = array("d")  # s, journal order
        self._kind = array("i")  # kind code of each latency
        self.kind_names: tuple[str, ...] = ()

    def add(self, cols: Columns) -> "MessageTally":
        """Count the rows of ``cols`` (a journal's columns, or a piece of them); returns self."""
        code, dup, nbytes, kind = cols["code"], cols["dup"], cols["bytes"], cols["kind_code"]
        self.kind_names = tuple(cols["kind_names"])
        for c in np.unique(kind).tolist():
            sel = kind == c
            got = _counts(code[sel], dup[sel], nbytes[sel])
            have = self._counts.get(c)
            self._counts[c] = got if have is None else [a + b for a, b in zip(have, got)]
        delivered = ~dup & (code == DELIVER)
        self._latency.frombytes(np.ascontiguousarray(cols["latency_s"][delivered], dtype=float).tobytes())
        self._kind.frombytes(np.ascontiguousarray(kind[delivered], dtype=np.int32).tobytes())
        return self

    def summary(self, duration_s: float, n_robots: int) -> dict[str, Any]:
        """As :func:`summarize` of every row added."""
        latency = np.frombuffer(self._latency, dtype=float) if len(self._latency) else np.zeros(0)
        kind = np.frombuffer(self._kind, dtype=np.int32) if len(self._kind) else np.zeros(0, np.int32)
        zero = [0] * len(_FIELDS)
        total = [sum(col) for col in zip(zero, *self._counts.values())]
        out = _block(total, latency, duration_s, n_robots)
        names = self.kind_names
        out["by_kind"] = {
            names[c]: _block(self._counts.get(c, zero), latency[kind == c], duration_s, n_robots)
            for c in sorted(range(len(names)), key=names.__getitem__)
        }
        return out


def summarize(cols: Columns, duration_s: float, n_robots: int) -> dict[str, Any]:
    """The ``messages`` block of ``summary.json`` from a journal's columns: totals, drops by reason,
    bytes, rates (per robot per second over ``duration_s``), delivery latency (p50, p95, p99, mean, max;
    seconds), and the same per message kind under ``by_kind``."""
    return MessageTally().add(cols).summary(duration_s, n_robots)


def messages_block(cols: Columns | MessageTally, duration_s: float, n_robots: int) -> MessagesBlock:
    """:func:`summarize` (or a tally's ``summary``) as the typed ``messages`` block of
    :class:`~syncsbc.measure.summary.Summary`."""
    tally = cols if isinstance(cols, MessageTally) else MessageTally().add(cols)
    return load(MessagesBlock, tally.summary(duration_s, n_robots))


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
