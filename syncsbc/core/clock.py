"""A robot's clock: local time from global time under a constant offset and drift.

``local = offset_s + (1 + drift_ppm * 1e-6) * t_global`` -- the model the fault timeline draws clocks
for (``faults.clocks``) and keeps one of per robot (``FaultTimeline.clocks``). A protocol host hands its
protocol local time and turns a timer's local delay into global seconds with :meth:`RobotClock.global_delay`.
"""

from __future__ import annotations


class RobotClock:
    """One robot's clock. ``offset_s`` seconds, ``drift_ppm`` parts per million (positive runs fast)."""

    __slots__ = ("offset_s", "drift_ppm", "rate")

    def __init__(self, offset_s: float = 0.0, drift_ppm: float = 0.0):
        self.offset_s = float(offset_s)
        self.drift_ppm = float(drift_ppm)
        self.rate = 1.0 + self.drift_ppm * 1e-6  #: local seconds per global second

    def local_time(self, t_global: float) -> float:
        """The clock's reading at global time ``t_global``, seconds."""
        return self.offset_s + self.rate * t_global

    def global_time(self, t_local: float) -> float:
        """The global time at which the clock reads ``t_local``, seconds."""
        return (t_local - self.offset_s) / self.rate

    def global_delay(self, local_delay_s: float) -> float:
        """Global seconds that pass while the clock advances ``local_delay_s`` seconds."""
        return local_delay_s / self.rate

    def __repr__(self) -> str:
        return f"RobotClock(offset_s={self.offset_s!r}, drift_ppm={self.drift_ppm!r})"


#: The clock of a robot whose local time is global time.
IDEAL = RobotClock()
