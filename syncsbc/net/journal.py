"""The message journal: every send, delivery and drop, in the order they happened; ``messages.csv``.

The medium writes entries in groups (one per message and outcome: "copies 3, 5 and 6 of message 12
delivered at 1.25 s"), which keeps recording cheap; ``rows()`` expands them, one row per event.
Columns of ``messages.csv``:

    time_s     time of the event, seconds (``t_s`` in files written before; still read)
    event      send | deliver | drop
    msg_id     message id (0, 1, 2, ... in send order)
    kind       message type (``Message.kind``)
    sender     sending robot
    receiver   receiving robot (empty on send rows)
    bytes      message size on the wire, bytes
    latency_s  delivery time minus send time, seconds (deliver rows only)
    reason     why a copy was dropped (drop rows only), one of ``REASONS``
    duplicate  1 for a duplicated copy, else 0

Floats are written with ``repr``, so a journal and its file are byte-identical across machines.
"""

from __future__ import annotations

import csv
from itertools import chain
from pathlib import Path
from typing import Iterator

import numpy as np

from ..core.columns import MESSAGES_COLUMNS, MESSAGES_COLUMNS_T_S
# The event codes and drop reasons, shared with the message statistics (syncsbc.measure.messages).
from ..core.message_events import (
    BLACKOUT,
    COLLISION,
    CRASHED,
    DELIVER,
    DROP,
    LOSS,
    OCCLUDED,
    OUT_OF_RANGE,
    PARTITION,
    QUEUE_FULL,
    REASONS,
    SEND,
)

COLUMNS = MESSAGES_COLUMNS  #: the header of messages.csv (declared in syncsbc.core.columns)

Row = tuple[float, str, int, str, int, int | None, int, float | None, str | None, int]


class MessageJournal:
    """Append-only record of message events. ``len(journal)`` is the number of rows."""

    def __init__(self) -> None:
        self.messages: list[tuple[float, int, str, int]] = []  #: per message id: (t_send_s, sender, kind, bytes)
        self.entries: list[tuple[float, int, int, tuple[int, ...], bool]] = []  #: (t_s, code, msg_id, receivers, dup)
        self._columns: tuple[int, dict[str, np.ndarray]] | None = None  # (entries it was built from, columns)

    def send(self, t: float, sender: int, kind: str, nbytes: int) -> int:
        """Record a broadcast at ``t`` seconds; returns its message id."""
        mid = len(self.messages)
        self.messages.append((t, sender, kind, nbytes))
        self.entries.append((t, SEND, mid, (), False))
        return mid

    def record(self, t: float, code: int, mid: int, receivers: tuple[int, ...], dup: bool = False) -> None:
        """Record that the copies of message ``mid`` to ``receivers`` were delivered (DELIVER) or dropped."""
        self.entries.append((t, code, mid, receivers, dup))

    def __len__(self) -> int:
        return sum(len(e[3]) if e[1] != SEND else 1 for e in self.entries)

    # ----------------------------------------------------------------- reading

    def rows(self) -> Iterator[Row]:
        """One row per event, in the order they happened (see the module docstring for the columns)."""
        msgs = self.messages
        for t, code, mid, receivers, dup in self.entries:
            t0, sender, kind, nbytes = msgs[mid]
            if code == SEND:
                yield (t, "send", mid, kind, sender, None, nbytes, None, None, 0)
                continue
            event = "deliver" if code == DELIVER else "drop"
            latency = t - t0 if code == DELIVER else None
            reason = None if code == DELIVER else REASONS[code - 2]
            for r in receivers:
                yield (t, event, mid, kind, sender, r, nbytes, latency, reason, int(dup))

    def columns(self) -> dict:
        """The rows as numpy arrays: t_s, code, msg_id, sender, receiver (-1 on sends), bytes, latency_s (NaN
        unless delivered), dup, kind_code (index into ``kind_names``, a tuple of the message kinds in order
        of first use). Cached until the next record."""
        if self._columns is not None and self._columns[0] == len(self.entries):
            return self._columns[1]
        entries = self.entries
        m = len(entries)
        size = np.fromiter((len(e[3]) if e[1] != SEND else 1 for e in entries), np.int64, m)
        t = np.repeat(np.fromiter((e[0] for e in entries), float, m), size)
        code = np.repeat(np.fromiter((e[1] for e in entries), np.int8, m), size)
        mid = np.repeat(np.fromiter((e[2] for e in entries), np.int64, m), size)
        dup = np.repeat(np.fromiter((e[4] for e in entries), bool, m), size)
        receiver = np.fromiter(
            chain.from_iterable(e[3] if e[1] != SEND else (-1,) for e in entries), np.int64, int(size.sum())
        )
        msgs = self.messages
        t_send = np.array([m[0] for m in msgs], dtype=float)
        sender = np.array([m[1] for m in msgs], dtype=np.int64)
        nbytes = np.array([m[3] for m in msgs], dtype=np.int64)
        names: dict[str, int] = {}
        kind = np.fromiter((names.setdefault(m[2], len(names)) for m in msgs), np.int64, len(msgs))
        latency = np.where(code == DELIVER, t - t_send[mid], np.nan)
        columns = {
            "t_s": t,
            "code": code,
            "msg_id": mid,
            "sender": sender[mid],
            "receiver": receiver,
            "bytes": nbytes[mid],
            "latency_s": latency,
            "dup": dup,
            "kind_code": kind[mid],
            "kind_names": tuple(names),
        }
        self._columns = (len(self.entries), columns)
        return columns

    # ----------------------------------------------------------------- files

    def write_csv(self, path: str | Path) -> Path:
        """Write ``messages.csv`` (header + one line per row, as ``rows()``); returns the path."""
        path = Path(path)
        msgs = self.messages
        kinds: dict[str, str] = {}
        with path.open("w", newline="", encoding="utf-8") as fh:
            write = fh.write
            write(",".join(COLUMNS) + "\n")
            for t, code, mid, receivers, dup in self.entries:
                t0, sender, kind, nbytes = msgs[mid]
                k = kinds.get(kind)
                if k is None:
                    k = kinds[kind] = _csv_field(kind)
                if code == SEND:
                    write(f"{t!r},send,{mid},{k},{sender},,{nbytes},,,0\n")
                    continue
                if code == DELIVER:
                    head, tail = f"{t!r},deliver,{mid},{k},{sender},", f",{nbytes},{t - t0!r},,{int(dup)}\n"
                else:
                    head, tail = f"{t!r},drop,{mid},{k},{sender},", f",{nbytes},,{REASONS[code - 2]},{int(dup)}\n"
                write("".join([f"{head}{r}{tail}" for r in receivers]))
        return path

    @classmethod
    def read_csv(cls, path: str | Path) -> "MessageJournal":
        """A journal from a ``messages.csv`` (one entry per row); ``write_csv`` gives the same bytes back."""
        journal = cls()
        codes = {"deliver": DELIVER, **{f"drop:{r}": c for r, c in DROP.items()}}
        with Path(path).open(newline="", encoding="utf-8") as fh:
            reader = csv.reader(fh)
            header = next(reader, None)
            if tuple(header or ()) not in (COLUMNS, MESSAGES_COLUMNS_T_S):
                raise ValueError(f"{path}: not a messages.csv (header {header})")
            for line in reader:
                t, ev, mid, kind, sender, receiver, nbytes, _lat, reason, dup = line
                if ev == "send":
                    if int(mid) != len(journal.messages):
                        raise ValueError(f"{path}: message ids out of order at msg_id {mid}")
                    journal.send(float(t), int(sender), kind, int(nbytes))
                else:
                    code = codes[ev if ev == "deliver" else f"drop:{reason}"]
                    journal.record(float(t), code, int(mid), (int(receiver),), dup == "1")
        return journal


def _csv_field(text: str) -> str:
    """``text`` as one CSV field, quoted the way ``csv.writer`` quotes (only when it must be)."""
    if any(c in text for c in ',"\r\n'):
        return '"' + text.replace('"', '""') + '"'
    return text
