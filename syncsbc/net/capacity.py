"""Channel capacity: each robot's transmit queue at a finite bitrate, and collisions at receivers.

A radio sends one message at a time, taking ``size_bytes * 8 / bitrate_bps`` seconds on air; later
messages wait in a FIFO queue of bounded length. Because service is FIFO and every message's airtime
is known when it is sent, the queue is computed when a message is sent, with no events of its own.

With collisions on, copies whose on-air intervals overlap at one receiver are all lost. A copy that
overlaps one sent later is always sent before its own delivery (its on-air interval starts no earlier
than its send time), so marking both copies when the later one is registered decides every collision
before either is delivered.
"""

from __future__ import annotations

from collections import deque


class TxQueues:
    """Per-robot FIFO transmit queues at ``bitrate_bps``; ``queue_limit`` messages may wait (None: any)."""

    def __init__(self, n_robots: int, bitrate_bps: float, queue_limit: int | None):
        self.bitrate_bps = float(bitrate_bps)
        self.queue_limit = queue_limit
        self._q: list[deque[tuple[float, float]]] = [deque() for _ in range(n_robots)]

    def airtime_s(self, nbytes: int) -> float:
        """Seconds a message of ``nbytes`` bytes is on air."""
        return nbytes * 8.0 / self.bitrate_bps

    def waiting(self, robot: int, now: float) -> int:
        """Messages of ``robot`` queued behind the one on air at ``now``."""
        q = self._q[robot]
        while q and q[0][1] <= now:
            q.popleft()
        return len(q) - (1 if q and q[0][0] <= now else 0)

    def enqueue(self, robot: int, now: float, nbytes: int) -> tuple[float, float] | None:
        """Queue a message sent at ``now``: its on-air interval (start_s, end_s), or None when the queue is full."""
        if self.queue_limit is not None and self.waiting(robot, now) >= self.queue_limit:
            return None
        q = self._q[robot]
        start = max(now, q[-1][1]) if q else now
        window = (start, start + self.airtime_s(nbytes))
        q.append(window)
        return window

    def clear(self, robot: int) -> None:
        """Empty ``robot``'s queue (its radio died); what was queued or on air never completes."""
        self._q[robot].clear()


class Collisions:
    """On-air intervals of copies at each receiver; overlapping ones are marked collided."""

    def __init__(self, n_robots: int):
        self._air: list[list[tuple[float, float, int]]] = [[] for _ in range(n_robots)]
        self._busy_until = [float("-inf")] * n_robots  # the latest end of an interval at each receiver, s
        self._hit: set[tuple[int, int]] = set()

    def add(self, key: int, receivers: list[int], start_s: float, end_s: float, now: float) -> None:
        """Register transmission ``key`` (a message id) on air over [start_s, end_s) at each receiver."""
        hit, airs, busy = self._hit, self._air, self._busy_until
        mine = (start_s, end_s, key)
        for j in receivers:
            if busy[j] <= now:  # every interval at j has ended: nothing to overlap
                airs[j] = [mine]
                busy[j] = end_s
                continue
            air = airs[j]
            if end_s > busy[j]:
                busy[j] = end_s
            # An interval that ended by now cannot overlap anything registered from now on.
            air = [iv for iv in air if iv[1] > now]
            for s, e, other in air:
                if s < end_s and start_s < e:
                    hit.add((other, j))
                    hit.add((key, j))
            air.append(mine)
            airs[j] = air

    def collided(self, key: int, receiver: int) -> bool:
        """Whether the copy of ``key`` at ``receiver`` collided (asked once, at its delivery)."""
        try:
            self._hit.remove((key, receiver))
        except KeyError:
            return False
        return True
