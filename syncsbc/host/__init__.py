"""One host for every way a protocol runs: timers in local time, radio and belief ports, one action rule.

``ProtocolHost`` (``host.py``) hosts one robot's protocol instance; ``Scheduler`` and its SimPy and heap
implementations (``scheduler.py``) are its time port; ``RobotClock`` (``syncsbc.core.clock``, shared with the fault timeline) turns global time
into the robot's local time; ``ProtocolError`` and the checks (``actions.py``) are the one rule for
what a protocol may answer. The simulator's on-board pipeline, the in-memory harness and the
conformance driver all host protocols through it; live mode needs only another scheduler and radio port.
"""

from .actions import ProtocolError
from ..core.clock import IDEAL, RobotClock
from .host import ProtocolHost
from .scheduler import HeapScheduler, Scheduler, SimPyScheduler, call_at

__all__ = [
    "ProtocolHost", "ProtocolError", "RobotClock", "IDEAL", "Scheduler", "SimPyScheduler", "HeapScheduler",
    "call_at",
]
