"""The message journal's event vocabulary: what can happen to a message, as names and as codes.

The medium's journal (``syncsbc.net.journal``) records events with these codes and writes their names
to ``messages.csv``; the message statistics (``syncsbc.measure.messages``) read the codes back from the
journal's columns. Declared here, below both, so the writer and the reader share one table.
"""

from __future__ import annotations

#: Why a copy may be dropped.
REASONS: tuple[str, ...] = (
    "out_of_range", "loss", "partition", "blackout", "collision", "queue_full", "crashed", "occluded",
)
#: Event codes: 0 send, 1 deliver, 2 + REASONS.index(reason) for a drop.
SEND, DELIVER = 0, 1
DROP: dict[str, int] = {reason: 2 + i for i, reason in enumerate(REASONS)}
OUT_OF_RANGE, LOSS, PARTITION, BLACKOUT, COLLISION, QUEUE_FULL, CRASHED, OCCLUDED = (DROP[r] for r in REASONS)
