"""The message journal: every send, delivery and drop, in the order they happened; ``messages.csv``.

The medium writes entries in groups (one per message and outcome: "copies 3, 5 and 6 of message 12
delivered at 1.25 s"), which keeps recording cheap; ``rows()`` expands them, one row per event.

Storage is columnar: new entries are appended as tuples (the cheapest thing for the medium's hot
path) and every ``CHUNK_ENTRIES`` sends the pending ones are compacted into numpy column chunks (per
entry: time, code, message id, duplicate flag, receiver count; per copy: receiver; per message: send
time, sender, kind, size), about 20 bytes per entry instead of a few hundred. A journal opened with a
``stream`` path also writes each compacted chunk's lines to that ``messages.csv`` as the run goes, so
the file is complete once ``close()`` has run and the text is never held in memory. Opened with
``keep=False`` as well, it drops each chunk once written (then what it reads back, ``rows()``,
``entries``, ``columns()``, comes from that file), and ``on_chunk`` is handed each chunk's rows as
columns (as ``columns()``) first, so statistics can be kept as the run goes; what stays for the whole
run is the per-message columns, 32 bytes a message.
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
from typing import IO, Callable, Iterator, NamedTuple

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


#: An entry's key packs its message id, event code and duplicate flag into one integer (see ``key``).
KEY_SHIFT = 5


def key(mid: int, code: int, dup: bool = False) -> int:
    """The packed key of an entry: ``mid << KEY_SHIFT | code << 1 | dup`` (codes are below 16)."""
    return mid << KEY_SHIFT | code << 1 | int(dup)


class Appenders(NamedTuple):
    """The journal's pending columns as bound appends, for the medium's hot path (each one C call and no
    new tracked object, so recording adds nothing for the garbage collector to walk).

    A send: ``t(t_s); key(mid << KEY_SHIFT); sender(i); nbytes(b); kind(k)`` with ``mid = len(senders)``
    before the append. A delivery or drop: ``t(t_s); key(...); receivers(tuple)``. Then ``journal.compact()``
    every ``CHUNK_ENTRIES`` sends, or when convenient."""

    t: Callable[[float], None]
    key: Callable[[int], None]
    receivers: Callable[[tuple[int, ...]], None]
    sender: Callable[[int], None]
    nbytes: Callable[[int], None]
    kind: Callable[[str], None]
    senders: array  #: per message id its sender: ``len(senders)`` is the next message id


class _Chunk:
    """Compacted entries: per entry t_s, code, msg_id, dup and its receiver count (0 on sends); the
    receivers of all entries, flat."""

    __slots__ = ("t", "code", "mid", "dup", "count", "receiver")

    def __init__(self, t: array, keys: array, receivers: list[tuple[int, ...]]):
        self.t = np.frombuffer(t, dtype=float).copy()
        k = np.frombuffer(keys, dtype=np.int64)
        self.code = ((k >> 1) & 15).astype(np.int8)
        self.mid = k >> KEY_SHIFT
        self.dup = (k & 1).astype(bool)
        count = np.zeros(len(k), dtype=np.int32)
        count[self.code != SEND] = np.fromiter(map(len, receivers), dtype=np.int32, count=len(receivers))
        self.count = count
        self.receiver = np.fromiter(chain.from_iterable(receivers), dtype=np.int32, count=int(count.sum()))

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
    ``close()`` (or ``write_csv`` with that path) when the run is over. ``keep``: hold the compacted
    chunks (False needs ``stream``: they are dropped once written). ``on_chunk(columns)``: called with
    the rows of every chunk compacted, as :meth:`columns` (each row once, in order)."""

    def __init__(self, stream: str | Path | None = None, *, keep: bool = True,
                 on_chunk: Callable[[dict], object] | None = None) -> None:
        if not keep and stream is None:
            raise ValueError("a journal that keeps no chunks needs a stream to read them back from")
        self.keep = keep
        self.on_chunk = on_chunk
        # Pending entries, as columns: time (s), packed key, receivers (non-send entries only).
        self._t = array("d")
        self._k = array("q")
        self._r: list[tuple[int, ...]] = []
        self._pending_kinds: list[str] = []  # kind of each message not yet compacted
        self._chunks: list[_Chunk] = []
        self._sends = 0  # sends recorded by send() since the last compaction
        # Per message: send time (s, compacted messages), sender, kind code (compacted), size (bytes).
        self._m_t = array("d")
        self._m_sender = array("q")
        self._m_kind = array("q")
        self._m_bytes = array("q")
        self._kinds: dict[str, int] = {}
        self._names: list[str] = []
        self._columns: tuple[tuple[int, int], dict[str, np.ndarray]] | None = None
        self._stream_path: Path | None = None
        self._fh: IO[str] | None = None
        self._csv_kinds: dict[str, str] = {}
        if stream is not None:
            self._stream_path = Path(stream)
            self._fh = self._stream_path.open("w", newline="", encoding="utf-8")
            self._fh.write(",".join(COLUMNS) + "\n")

    @property
    def n_messages(self) -> int:
        """Messages sent so far (the next message id)."""
        return len(self._m_sender)

    def send(self, t: float, sender: int, kind: str, nbytes: int) -> int:
        """Record a broadcast at ``t`` seconds; returns its message id."""
        mid = len(self._m_sender)
        self._t.append(t)
        self._k.append(mid << KEY_SHIFT)
        self._m_sender.append(sender)
        self._m_bytes.append(nbytes)
        self._pending_kinds.append(kind)
        self._sends += 1
        if self._sends >= CHUNK_ENTRIES:
            self.compact()
        return mid

    def record(self, t: float, code: int, mid: int, receivers: tuple[int, ...], dup: bool = False) -> None:
        """Record that the copies of message ``mid`` to ``receivers`` were delivered (DELIVER) or dropped."""
        self._t.append(t)
        self._k.append(mid << KEY_SHIFT | code << 1 | int(dup))
        self._r.append(receivers)

    def appenders(self) -> Appenders:
        """The pending columns' appends (see ``Appenders``), for the medium's hot path."""
        return Appenders(self._t.append, self._k.append, self._r.append, self._m_sender.append,
                         self._m_bytes.append, self._pending_kinds.append, self._m_sender)

    def __len__(self) -> int:
        if not self.keep:
            return len(self._read_back())
        self.compact()
        return sum(int(c.rows().sum()) for c in self._chunks)

    def _read_back(self) -> "MessageJournal":
        """The journal read from this one's stream (all compacted first): one entry per row."""
        self.compact()
        if self._fh is not None:
            self._fh.flush()
        return MessageJournal.read_csv(self._stream_path)

    # ----------------------------------------------------------------- storage

    def compact(self) -> None:
        """Move the pending messages and entries into column chunks (and their lines into the stream).
        Any time is fine: what the journal reads back does not depend on where chunks begin."""
        self._sends = 0
        kinds = self._pending_kinds
        if kinds:
            codes, names = self._kinds, self._names
            try:
                out = list(map(codes.__getitem__, kinds))  # every kind seen before: one C loop
            except KeyError:
                out = []
                for kind in kinds:
                    c = codes.get(kind)
                    if c is None:
                        c = codes[kind] = len(names)
                        names.append(kind)
                    out.append(c)
            self._m_kind.extend(out)
            kinds.clear()  # the same list: appenders() stay bound to it
        if not self._t:
            return
        chunk = _Chunk(self._t, self._k, self._r)
        # Emptied in place: appenders() stay bound to these objects.
        del self._t[:]
        del self._k[:]
        self._r.clear()
        sends = chunk.code == SEND
        if sends.any():
            self._m_t.frombytes(chunk.t[sends].tobytes())  # float64, as array('d') holds them
        if self.keep:
            self._chunks.append(chunk)
        if self._fh is not None:
            self._write_lines(self._fh, chunk.entries())
        if self.on_chunk is not None:
            self.on_chunk(self._expand([chunk]))

    _compact = compact

    @property
    def messages(self) -> list[tuple[float, int, str, int]]:
        """Per message id: (t_send_s, sender, kind, bytes)."""
        self.compact()
        names = self._names
        return [(t, s, names[k], b) for t, s, k, b in zip(self._m_t, self._m_sender, self._m_kind, self._m_bytes)]

    @property
    def entries(self) -> list[Entry]:
        """Every entry (t_s, code, msg_id, receivers, dup) in order; receivers is () on sends (one entry
        per row when the journal keeps no chunks)."""
        if not self.keep:
            return self._read_back().entries
        self.compact()
        return [e for c in self._chunks for e in c.entries()]

    def _all_entries(self) -> Iterator[Entry]:
        if not self.keep:
            yield from self._read_back()._all_entries()
            return
        self.compact()
        for c in self._chunks:
            yield from c.entries()

    @property
    def kind_names(self) -> tuple[str, ...]:
        """The message kinds in order of first use (``kind_code`` indexes it)."""
        self.compact()
        return tuple(self._names)

    def send_table(self) -> tuple[np.ndarray, list[str], np.ndarray, np.ndarray]:
        """Every broadcast in send order: (send times (M,) s, kinds, sizes (M,) bytes, senders (M,)), as
        ``syncsbc.measure.messages.sends`` and ``send_senders`` of :meth:`columns`, kept chunks or not."""
        self.compact()
        names = self._names
        return (np.frombuffer(self._m_t, dtype=float).copy(), [names[k] for k in self._m_kind],
                np.frombuffer(self._m_bytes, dtype=np.int64).copy(), np.frombuffer(self._m_sender, dtype=np.int64).copy())

    def _message(self, mid: int) -> tuple[float, int, str, int]:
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
        if not self.keep:
            return self._read_back().columns()
        self.compact()
        key = (len(self._m_sender), len(self._chunks))
        if self._columns is not None and self._columns[0] == key:
            return self._columns[1]
        columns = self._expand(self._chunks)
        self._columns = (key, columns)
        return columns

    def _expand(self, chunks: list[_Chunk]) -> dict:
        """The rows of ``chunks`` as :meth:`columns` (messages compacted up to them)."""
        size = np.concatenate([c.rows() for c in chunks]) if chunks else np.zeros(0, np.int32)

        def expand(name: str, dtype) -> np.ndarray:
            if not chunks:
                return np.zeros(0, dtype)
            return np.repeat(np.concatenate([getattr(c, name) for c in chunks]), size).astype(dtype, copy=False)

        t, code, mid, dup = expand("t", float), expand("code", np.int8), expand("mid", np.int64), expand("dup", bool)
        receiver = np.full(len(code), -1, dtype=np.int64)
        if chunks:
            receiver[code != SEND] = np.concatenate([c.receiver for c in chunks])
        # Indexing copies: no view of the growing arrays outlives this call.
        t_send = np.frombuffer(self._m_t, dtype=float)[mid]
        sender = np.frombuffer(self._m_sender, dtype=np.int64)[mid]
        nbytes = np.frombuffer(self._m_bytes, dtype=np.int64)[mid]
        kind = np.frombuffer(self._m_kind, dtype=np.int64)[mid]
        latency = np.where(code == DELIVER, t - t_send, np.nan)
        return {
            "t_s": t,
            "code": code,
            "msg_id": mid,
            "sender": sender,
            "receiver": receiver,
            "bytes": nbytes,
            "latency_s": latency,
            "dup": dup,
            "kind_code": kind,
            "kind_names": tuple(self._names),
        }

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
                    if int(mid) != journal.n_messages:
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
