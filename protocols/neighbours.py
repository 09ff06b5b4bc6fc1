"""Who a robot has heard, when, and the last held state I_j each neighbour sent.

A robot knows its neighbours only from messages. An entry is live while its last message of any
kind is younger than ``ttl_s`` seconds. Held states carry the sender's sequence number so that a
late (reordered) or duplicated message never overwrites a newer state; a state older than ``ttl_s``
is replaced by whatever arrives next, which lets a robot that restarted with a fresh counter be
heard again.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Neighbour:
    heard_s: float
    state: np.ndarray | None = None
    state_seq: int = -1
    state_s: float = float("-inf")


class NeighbourTable:
    """Neighbours heard within the last ``ttl_s`` seconds, with their last held state."""

    def __init__(self, ttl_s: float = 3.0):
        if ttl_s <= 0:
            raise ValueError("neighbour ttl must be > 0 s")
        self.ttl_s = float(ttl_s)
        self._entries: dict[int, Neighbour] = {}

    def heard(self, now: float, sender: int) -> None:
        """Record that ``sender`` was heard at ``now``."""
        entry = self._entries.get(sender)
        if entry is None:
            self._entries[sender] = Neighbour(heard_s=now)
        else:
            entry.heard_s = max(entry.heard_s, now)

    def offer_state(self, now: float, sender: int, seq: int, state) -> bool:
        """Store ``state`` (I_j) unless a newer one from ``sender`` is held; returns True if stored."""
        self.heard(now, sender)
        entry = self._entries[sender]
        stale = now - entry.state_s >= self.ttl_s
        if seq > entry.state_seq or stale:
            entry.state = np.asarray(state, dtype=float).copy()
            entry.state_seq = int(seq)
            entry.state_s = now
            return True
        return False

    def live(self, now: float) -> list[int]:
        """Ids heard within ``ttl_s`` seconds, sorted."""
        self._purge(now)
        return sorted(self._entries)

    def states(self, now: float) -> dict[int, np.ndarray]:
        """Last held state of every live neighbour that has sent one."""
        self._purge(now)
        return {j: e.state for j, e in sorted(self._entries.items()) if e.state is not None}

    def disagreement(self, now: float, own: np.ndarray | None) -> float:
        """n_i = sum over live neighbours of ||own - I_j||^2 (0 when ``own`` is None or nobody is known)."""
        if own is None:
            return 0.0
        total = 0.0
        for state in self.states(now).values():
            d = own - state
            total += float(d @ d)
        return total

    def clear(self) -> None:
        self._entries.clear()

    def _purge(self, now: float) -> None:
        dead = [j for j, e in self._entries.items() if now - e.heard_s >= self.ttl_s]
        for j in dead:
            del self._entries[j]
