"""Wire encodings shared by the message types: field widths in bytes and float32 rounding.

Every message is what a radio would carry: real values travel as float32, so constructors round
them (``f32``) and receivers see exactly what the declared size can hold.
"""

from __future__ import annotations

from typing import Iterable

import numpy as np

SEQ_BYTES = 4  #: per-sender sequence number, u32 (restart count in the top 8 bits)
F32_BYTES = 4  #: one float32
EPOCH_BYTES = 4  #: Lamport epoch, u32
ID_BYTES = 2  #: robot id, u16
COUNT_BYTES = 1  #: a small count, u8
CLASS_BYTES = 1  #: a class index, u8

SEQ_BOOT_SHIFT = 24  #: the restart count occupies bits 24..31 of a sequence number


def f32(values: Iterable[float]) -> tuple[float, ...]:
    """Round to float32 and return plain Python floats."""
    return tuple(float(x) for x in np.asarray(list(values), dtype=np.float32))


def bits_bytes(n: int) -> int:
    """Bytes of a packed bit field of ``n`` bits."""
    return (int(n) + 7) // 8
