"""The host's time port: what global time it is, and "call this later".

A :class:`Scheduler` is anything with ``now()`` (global seconds) and ``call_later(delay_s, fn)`` (run
``fn()`` once, ``delay_s`` global seconds from now; callbacks due at one instant run in the order they
were scheduled). Two ship here:

* :class:`SimPyScheduler` -- callbacks on a SimPy environment's event heap (the simulator, and the
  harness when it runs over the radio medium);
* :class:`HeapScheduler` -- a bare ``heapq`` event loop (the in-memory harness).

A live runner provides the same two methods over an asyncio loop (``loop.time()`` less the start,
``loop.call_later``); nothing else in the host knows which one it runs on.
"""

from __future__ import annotations

import heapq
from typing import Callable, Protocol


class Scheduler(Protocol):
    """Global time, seconds, and deferred calls."""

    def now(self) -> float: ...

    def call_later(self, delay_s: float, fn: Callable[[], None]) -> None: ...


def call_at(scheduler: Scheduler, t_s: float, fn: Callable[[], None]) -> None:
    """Run ``fn()`` at global time ``t_s`` (now, if ``t_s`` has passed)."""
    scheduler.call_later(max(0.0, t_s - scheduler.now()), fn)


class SimPyScheduler:
    """Deferred calls as SimPy timeouts on ``env`` (one bare event each, no process)."""

    __slots__ = ("env", "_timeout")

    def __init__(self, env):
        self.env = env
        self._timeout = env.timeout

    def now(self) -> float:
        return self.env.now

    def call_later(self, delay_s: float, fn: Callable[[], None]) -> None:
        self._timeout(delay_s).callbacks.append(lambda _ev: fn())

    def run(self, until_s: float) -> None:
        """Process every event due at or before ``until_s`` (inclusive, unlike ``env.run(until)``)."""
        env = self.env
        while env.peek() <= until_s:
            env.step()


class HeapScheduler:
    """A minimal event loop: (time, order) on a heap, ``run(until_s)`` inclusive."""

    __slots__ = ("_now", "_heap", "_order")

    def __init__(self, start_s: float = 0.0):
        self._now = float(start_s)
        self._heap: list[tuple[float, int, Callable[[], None]]] = []
        self._order = 0

    def now(self) -> float:
        return self._now

    def call_later(self, delay_s: float, fn: Callable[[], None]) -> None:
        self._order += 1
        heapq.heappush(self._heap, (self._now + delay_s, self._order, fn))

    def call_at(self, t_s: float, fn: Callable[[], None]) -> None:
        """Run ``fn()`` at global time ``t_s`` exactly (no clamping: a past time runs next)."""
        self._order += 1
        heapq.heappush(self._heap, (t_s, self._order, fn))

    def run(self, until_s: float) -> None:
        """Run every callback due at or before ``until_s`` global seconds, in (time, order)."""
        heap = self._heap
        pop = heapq.heappop
        while heap and heap[0][0] <= until_s:
            t, _, fn = pop(heap)
            self._now = t
            fn()
