"""The datagram a live robot sends: an envelope and the message's fields, byte for byte reversible.

A protocol's messages are frozen dataclasses (``syncsbc.protocols.base.Message``) whose fields are
ints, floats, bools, strings and tuples / frozensets of those. ``encode`` writes every field in
declaration order with a one-byte type tag; ``decode`` rebuilds an equal message (floats travel as
IEEE doubles, so a value the protocol rounded to float32 arrives exactly). The message class is
named by ``module:qualname`` and looked up among the Message classes already loaded in the receiving
process (a datagram never makes a process import anything).

Envelope (little-endian): magic ``b"SB"``, version u8, flags u8 (bit 0: a duplicated copy),
sender u16, incarnation u16 (how many times the sender's process was restarted), sequence u32 (the
sender's message counter in this incarnation), send time f64 (run seconds), then the message.

The datagram's length is not ``Message.size_bytes()``: this encoding is self-describing for any
message class. The journal records the declared size, as the simulator does.
"""

from __future__ import annotations

import dataclasses
import struct
from typing import Any

import numpy as np

from ..protocols.base import Message

MAGIC = b"SB"
VERSION = 1
DUPLICATE = 1  #: flag bit of a duplicated copy

_ENVELOPE = struct.Struct("<2sBBHHId")
ENVELOPE_BYTES = _ENVELOPE.size

_NONE, _FALSE, _TRUE, _INT, _FLOAT, _STR, _TUPLE, _FROZENSET, _LIST = range(9)
_I64 = struct.Struct("<q")
_F64 = struct.Struct("<d")
_U32 = struct.Struct("<I")


class DecodeError(ValueError):
    """A datagram that is not one of ours, or names a message class this process does not know."""


@dataclasses.dataclass(frozen=True)
class Envelope:
    """What travels around a message: who sent it, which copy, when (run seconds)."""

    sender: int
    incarnation: int
    seq: int
    t_send_s: float
    duplicate: bool = False


def class_name(cls: type) -> str:
    return f"{cls.__module__}:{cls.__qualname__}"


def _message_classes() -> dict[str, type]:
    found: dict[str, type] = {}
    todo = [Message]
    while todo:
        cls = todo.pop()
        found[class_name(cls)] = cls
        todo.extend(cls.__subclasses__())
    return found


_CLASSES: dict[str, type] = {}


def _lookup(name: str) -> type:
    cls = _CLASSES.get(name)
    if cls is None:
        _CLASSES.update(_message_classes())  # classes loaded since the last look
        cls = _CLASSES.get(name)
        if cls is None:
            raise DecodeError(f"unknown message class {name}")
    return cls


def _put_int(out: bytearray, value: Any) -> None:
    out.append(_INT)
    out += _I64.pack(int(value))


def _put_float(out: bytearray, value: Any) -> None:
    out.append(_FLOAT)
    out += _F64.pack(float(value))


def _put_str(out: bytearray, value: str) -> None:
    data = value.encode("utf-8")
    out.append(_STR)
    out += _U32.pack(len(data)) + data


def _put_seq(out: bytearray, value: Any) -> None:
    t = type(value)
    items = sorted(value, key=repr) if t is frozenset else value
    out.append(_FROZENSET if t is frozenset else _LIST if t is list else _TUPLE)
    out += _U32.pack(len(items))
    for item in items:
        put = _PUT.get(type(item))
        if put is None:
            _put(out, item)
        else:
            put(out, item)


def _put_bool(out: bytearray, value: Any) -> None:
    out.append(_TRUE if value else _FALSE)


def _put_none(out: bytearray, value: Any) -> None:
    out.append(_NONE)


#: Writers by exact type (the hot path); anything else goes through _put's checks.
_PUT = {int: _put_int, float: _put_float, str: _put_str, tuple: _put_seq, list: _put_seq, frozenset: _put_seq,
        bool: _put_bool, type(None): _put_none}


def _put(out: bytearray, value: Any) -> None:
    put = _PUT.get(type(value))
    if put is not None:
        put(out, value)
    elif isinstance(value, (bool, np.bool_)):
        _put_bool(out, value)
    elif isinstance(value, (int, np.integer)):
        _put_int(out, value)
    elif isinstance(value, (float, np.floating)):
        _put_float(out, value)
    elif isinstance(value, str):
        _put_str(out, value)
    elif isinstance(value, (tuple, list, frozenset)):
        _put_seq(out, value)
    else:
        raise TypeError(f"cannot encode a field of type {type(value).__name__}")


_unpack_i64, _unpack_f64, _unpack_u32 = _I64.unpack_from, _F64.unpack_from, _U32.unpack_from


def _get(data: bytes, pos: int) -> tuple[Any, int]:
    tag = data[pos]
    pos += 1
    if tag == _INT:
        return _unpack_i64(data, pos)[0], pos + 8
    if tag == _FLOAT:
        return _unpack_f64(data, pos)[0], pos + 8
    if tag in (_TUPLE, _FROZENSET, _LIST):
        (n,) = _unpack_u32(data, pos)
        pos += 4
        items = []
        for _ in range(n):
            item, pos = _get(data, pos)
            items.append(item)
        return (tuple(items) if tag == _TUPLE else frozenset(items) if tag == _FROZENSET else items), pos
    if tag == _NONE:
        return None, pos
    if tag in (_FALSE, _TRUE):
        return tag == _TRUE, pos
    if tag == _STR:
        (n,) = _unpack_u32(data, pos)
        pos += 4
        return data[pos : pos + n].decode("utf-8"), pos + n
    raise DecodeError(f"unknown field tag {tag}")


#: Each message class's field names (dataclasses.fields is slow to ask per message).
_FIELDS: dict[type, tuple[str, ...]] = {}


def encode(envelope: Envelope, message: Message) -> bytes:
    """The datagram carrying ``message`` in ``envelope``."""
    out = bytearray(_ENVELOPE.pack(MAGIC, VERSION, DUPLICATE if envelope.duplicate else 0, envelope.sender,
                                   envelope.incarnation, envelope.seq, envelope.t_send_s))
    cls = type(message)
    names = _FIELDS.get(cls)
    if names is None:
        names = _FIELDS[cls] = tuple(f.name for f in dataclasses.fields(message))
    _put_str(out, class_name(cls))
    out += _U32.pack(len(names))
    for name in names:
        _put_str(out, name)
        _put(out, getattr(message, name))
    return bytes(out)


def decode(data: bytes) -> tuple[Envelope, Message]:
    """(envelope, message) of a datagram written by :func:`encode`; DecodeError otherwise."""
    try:
        magic, version, flags, sender, incarnation, seq, t_send = _ENVELOPE.unpack_from(data, 0)
        if magic != MAGIC or version != VERSION:
            raise DecodeError("not a syncsbc datagram")
        name, pos = _get(data, ENVELOPE_BYTES)
        cls = _lookup(name)
        (n,) = _U32.unpack_from(data, pos)
        pos += 4
        values = {}
        for _ in range(n):
            key, pos = _get(data, pos)
            values[key], pos = _get(data, pos)
        if pos != len(data):
            raise DecodeError(f"{len(data) - pos} trailing bytes")
        message = cls(**values)
    except DecodeError:
        raise
    except (struct.error, IndexError, TypeError, UnicodeDecodeError) as exc:
        raise DecodeError(f"malformed datagram: {exc}") from None
    return Envelope(sender, incarnation, seq, t_send, bool(flags & DUPLICATE)), message
