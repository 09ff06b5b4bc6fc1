"""The message journal: every send, delivery and drop, in the order they happened; ``messages.csv``.

The medium writes entries in groups (one per message and outcome: "copies 3, 5 and 6 of message 12
delivered at 1.25 s"), which keeps recording cheap; ``rows()`` expands them, one row per event.

Storage is columnar: new entries are appended as tuples (the cheapest thing for the medium's hot
path) and every ``CHUNK_ENTRIES`` sends the pending ones are compacted into numpy column chunks (per
entry: time, code, message id, duplicate flag, receiver count; per copy: receiver; per message: send
time, sender, kind, size), about 20 bytes per entry instead of a few hundred. A journal opened with a
``stream`` path also writes each compacted chunk's lines to that ``messages.csv`` as the run goes, so
the file is complete once ``close()`` has run and the text is never held in memory.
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

Floats are written with ``repr``, so a journal and its file are byte-identical across machines, and a
streamed file is byte-identical to one written at the end.
"""

from __future__ import annotations

import csv
import shutil
from array import array
from itertools import chain
from pathlib import Path
from typing import IO, Callable, Iterator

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

#: Sends between two compactions of the pending entries into column chunks.
CHUNK_ENTRIES = 1 << 11

Row = tuple[float, str, int, str, int, int | None, int, float | None, str | None, int]
Entry = tuple[float, int, int, tuple[int, ...], bool]  #: (t_s, code, msg_id, receivers, dup); () on sends


class _Chunk:
    """Compacted entries: per entry t_s, code, msg_id, dup and its receiver count (0 on sends); the
    receivers of all entries, flat."""

    __slots__ = ("t", "code", "mid", "dup", "count", "receiver")

    def __init__(self, entries: list[Entry]):
        t, code, mid, receivers, dup = zip(*entries)  # columns as tuples, transposed in C
        self.t = np.array(t, dtype=float)
        self.code = np.array(code, dtype=np.int8)
        self.mid = np.array(mid, dtype=np.int64)
        self.dup = np.array(dup, dtype=bool)
        self.count = np.array(list(map(len, receivers)), dtype=np.int32)
        self.receiver = np.array(list(chain.from_iterable(receivers)), dtype=np.int32)

    def rows(self) -> np.ndarray:
        """Rows of each entry: its receivers, or 1 for a send."""
        return np.where(self.code == SEND, 1, self.count)

    def entries(self) -> Iterator[Entry]:
        ends = np.cumsum(self.count).tolist()
        receivers = self.receiver.tolist()
        start = 0
        for t, code, mid, dup, end in zip(self.t.tolist(), self.code.tolist(), self.mid.tolist(), self.dup.tolist(), ends):
            yield (t, code, mid, tuple(receivers[start:end]), dup)
            start = end


class MessageJournal:
    """Append-only record of message events. ``len(journal)`` is the number of rows.

    ``stream``: a ``messages.csv`` path written as the journal fills (see the module docstring); call
    ``close()`` (or ``write_csv`` with that path) when the run is over."""

    def __init__(self, stream: str | Path | None = None) -> None:
        self._pending: list[Entry] = []
        self._pending_msgs: list[tuple[float, int, str, int]] = []
        self._chunks: list[_Chunk] = []
        self._sends = 0  # sends since the last compaction
        self._n_msgs = 0
        # Per message, compacted: send time (s), sender, kind code, size (bytes).
        self._m_t = array("d")
        self._m_sender = array("q")
        self._m_kind = array("q")
        self._m_bytes = array("q")
        self._kinds: dict[str, int] = {}
        self._names: list[str] = []
        self._columns: tuple[int, dict[str, np.ndarray]] | None = None
        self._stream_path: Path | None = None
        self._fh: IO[str] | None = None
        self._csv_kinds: dict[str, str] = {}
        if stream is not None:
            self._stream_path = Path(stream)
            self._fh = self._stream_path.open("w", newline="", encoding="utf-8")
            self._fh.write(",".join(COLUMNS) + "\n")

    def send(self, t: float, sender: int, kind: str, nbytes: int) -> int:
        """Record a broadcast at ``t`` seconds; returns its message id."""
        mid = self._n_msgs
        self._n_msgs = mid + 1
        self._pending_msgs.append((t, sender, kind, nbytes))
        self._pending.append((t, SEND, mid, (), False))
        self._sends += 1
        if self._sends >= CHUNK_ENTRIES:
            self._compact()
        return mid

    def record(self, t: float, code: int, mid: int, receivers: tuple[int, ...], dup: bool = False) -> None:
        """Record that the copies of message ``mid`` to ``receivers`` were delivered (DELIVER) or dropped."""
        self._pending.append((t, code, mid, receivers, dup))

    def appender(self) -> Callable[[Entry], None]:
        """``append((t_s, code, msg_id, receivers, dup))``: ``record`` as one C call, for the medium's hot path."""
        return self._pending.append

    def __len__(self) -> int:
        done = sum(int(c.rows().sum()) for c in self._chunks)
        return done + sum(len(e[3]) if e[1] != SEND else 1 for e in self._pending)

    # ----------------------------------------------------------------- storage

    def _compact(self) -> None:
        """Move the pending messages and entries into column chunks (and their lines into the stream)."""
        self._sends = 0
        msgs = self._pending_msgs
        if msgs:
            kinds, names = self._kinds, self._names
            for m in msgs:
                if m[2] not in kinds:
                    kinds[m[2]] = len(names)
                    names.append(m[2])
            self._m_t.extend([m[0] for m in msgs])
            self._m_sender.extend([m[1] for m in msgs])
            self._m_kind.extend([kinds[m[2]] for m in msgs])
            self._m_bytes.extend([m[3] for m in msgs])
            self._pending_msgs = []
        if not self._pending:
            return
        entries = self._pending.copy()
        self._pending.clear()  # the same list: appender() stays bound to it
        if self._fh is not None:
            self._write_lines(self._fh, entries)
        self._chunks.append(_Chunk(entries))

    @property
    def messages(self) -> list[tuple[float, int, str, int]]:
        """Per message id: (t_send_s, sender, kind, bytes)."""
        names = self._names
        done = [(t, s, names[k], b) for t, s, k, b in zip(self._m_t, self._m_sender, self._m_kind, self._m_bytes)]
        return done + self._pending_msgs

    @property
    def entries(self) -> list[Entry]:
        """Every entry (t_s, code, msg_id, receivers, dup) in order; receivers is () on sends."""
        return [e for c in self._chunks for e in c.entries()] + self._pending

    def _all_entries(self) -> Iterator[Entry]:
        for c in self._chunks:
            yield from c.entries()
        yield from self._pending

    def _message(self, mid: int) -> tuple[float, int, str, int]:
        done = len(self._m_t)
        if mid >= done:
            return self._pending_msgs[mid - done]
        return self._m_t[mid], self._m_sender[mid], self._names[self._m_kind[mid]], self._m_bytes[mid]

    # ----------------------------------------------------------------- reading

    def rows(self) -> Iterator[Row]:
        """One row per event, in the order they happened (see the module docstring for the columns)."""
        msg = self._message
        for t, code, mid, receivers, dup in self._all_entries():
            t0, sender, kind, nbytes = msg(mid)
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
        key = (self._n_msgs, len(self._chunks), len(self._pending))
        if self._columns is not None and self._columns[0] == key:
            return self._columns[1]
        self._compact()
        chunks = self._chunks
        size = np.concatenate([c.rows() for c in chunks]) if chunks else np.zeros(0, np.int32)

        def expand(name: str, dtype) -> np.ndarray:
            if not chunks:
                return np.zeros(0, dtype)
            return np.repeat(np.concatenate([getattr(c, name) for c in chunks]), size).astype(dtype, copy=False)

        t, code, mid, dup = expand("t", float), expand("code", np.int8), expand("mid", np.int64), expand("dup", bool)
        receiver = np.full(len(code), -1, dtype=np.int64)
        if chunks:
            receiver[code != SEND] = np.concatenate([c.receiver for c in chunks])
        t_send = np.frombuffer(self._m_t, dtype=float).copy()
        sender = np.frombuffer(self._m_sender, dtype=np.int64).copy()
        nbytes = np.frombuffer(self._m_bytes, dtype=np.int64).copy()
        kind = np.frombuffer(self._m_kind, dtype=np.int64).copy()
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
            "kind_names": tuple(self._names),
        }
        self._columns = ((self._n_msgs, len(self._chunks), 0), columns)
        return columns

    # ----------------------------------------------------------------- files

    def _write_lines(self, fh: IO[str], entries) -> None:
        """The lines of ``entries`` (as ``rows()``), appended to ``fh``."""
        msg, kinds, write = self._message, self._csv_kinds, fh.write
        for t, code, mid, receivers, dup in entries:
            t0, sender, kind, nbytes = msg(mid)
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

    def close(self) -> None:
        """Write what is pending to the stream and close it (nothing to do without one)."""
        if self._fh is not None:
            self._compact()
            self._fh.close()
            self._fh = None

    @property
    def stream_path(self) -> Path | None:
        """The ``messages.csv`` this journal streams to, or None."""
        return self._stream_path

    def write_csv(self, path: str | Path) -> Path:
        """Write ``messages.csv`` (header + one line per row, as ``rows()``); returns the path. A streamed
        journal closes its stream and copies it there (nothing to copy when ``path`` is the stream)."""
        path = Path(path)
        if self._stream_path is not None:
            self.close()
            if path.resolve() != self._stream_path.resolve():
                shutil.copyfile(self._stream_path, path)
            return path
        with path.open("w", newline="", encoding="utf-8") as fh:
            fh.write(",".join(COLUMNS) + "\n")
            self._csv_kinds = {}
            self._write_lines(fh, self._all_entries())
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
                    if int(mid) != journal._n_msgs:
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
