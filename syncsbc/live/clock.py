"""Real time for the host: an asyncio scheduler on the machine's monotonic clock, optionally faster.

Every process of a live run reads ``time.monotonic()`` (CLOCK_MONOTONIC: one clock for every process
of the machine) and subtracts one common start instant ``t0``, so run times agree across processes.
``scale`` k > 1 runs the protocol timers and the replay k times faster than real time: run time
``now() = k (monotonic - t0)`` and a delay of d run seconds waits d / k real seconds. Run times are
what the host, the journal and the belief log see.

A callback that raises ends the robot's run: the error is kept in ``failure`` and ``on_failure()``
is called (the robot reports it and stops), instead of asyncio's log-and-continue; once ``failure``
is set no further callback runs.
"""

from __future__ import annotations

import asyncio
import time
from typing import Callable


class RealTimeScheduler:
    """The host's time port (``now()``, ``call_later(delay_s, fn)``) on ``loop``, from ``t0`` (monotonic s)."""

    def __init__(self, loop: asyncio.AbstractEventLoop, t0: float, scale: float = 1.0):
        if scale <= 0:
            raise ValueError("time scale must be > 0")
        self.loop = loop
        self.t0 = float(t0)
        self.scale = float(scale)
        self.failure: BaseException | None = None
        self.on_failure: Callable[[], None] = loop.stop

    def now(self) -> float:
        """Run time, seconds."""
        return (time.monotonic() - self.t0) * self.scale

    def real_delay(self, delay_s: float) -> float:
        """Real seconds for ``delay_s`` run seconds."""
        return max(0.0, delay_s) / self.scale

    def call_later(self, delay_s: float, fn: Callable[[], None]) -> asyncio.TimerHandle:
        return self.loop.call_later(self.real_delay(delay_s), self._guard, fn)

    def call_at(self, t_s: float, fn: Callable[[], None]) -> asyncio.TimerHandle:
        """Run ``fn()`` at run time ``t_s`` (now, if it has passed)."""
        return self.loop.call_at(self.t0 + max(0.0, t_s) / self.scale, self._guard, fn)

    def _guard(self, fn: Callable[[], None]) -> None:
        if self.failure is not None:
            return
        try:
            fn()
        except BaseException as exc:  # noqa: BLE001 - the run stops with it, reported by the robot
            self.failure = exc
            self.on_failure()
