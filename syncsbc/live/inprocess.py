"""One-process mode (``--mode asyncio``): every robot on one asyncio loop, each with its own UDP socket.

Cheaper than a process per robot (one interpreter, no start-up per robot), and the robots still
exchange real datagrams over loopback. A crash here is the host's crash (timers dropped, nothing
heard) and a restart the host's restart, at the fault timeline's times, as in the simulator: there
is no process to kill. The run stops itself at its duration; Ctrl-C or a robot's failure stops every
robot and closes every socket.
"""

from __future__ import annotations

import asyncio
import time
from dataclasses import replace

from ..errors import RunFailure
from ..net.faults import CrashEvent
from .robot import LiveRobot, RobotPlan, Shared

END_GRACE_S = 5.0  #: real seconds past the run's end after which the loop is stopped regardless


def run_in_process(plans: list[RobotPlan], socks: list, crash_events: list[CrashEvent], scale: float,
                   duration_s: float) -> None:
    """Run every robot of ``plans`` on one loop until the run's end; RunFailure if one of them failed."""
    loop = asyncio.new_event_loop()
    robots: list[LiveRobot] = []
    try:
        t0 = time.monotonic() + 0.2
        shared = Shared.of(plans[0])
        robots = [LiveRobot(replace(p, t0=t0, durable=False), shared, loop, s) for p, s in zip(plans, socks)]
        sched = robots[0].sched if robots else None

        def stop_all(_fut=None) -> None:
            if _fut is not None and _fut.result() is None:
                return
            for r in robots:
                r.stop()

        for r in robots:
            r.start()
            r.done.add_done_callback(stop_all)
        for ev in crash_events:
            if ev.time_s < duration_s:
                robot = robots[ev.robot]
                sched.call_at(ev.time_s, robot.crash if ev.crashed else lambda r=robot, k=ev.keep_state: r.restart(k))
        wait = asyncio.gather(*(r.done for r in robots))
        results = loop.run_until_complete(asyncio.wait_for(wait, duration_s / scale + END_GRACE_S))
        for r, failure in zip(robots, results):
            if failure is not None:
                raise RunFailure(f"robot {r.robot} stopped: {type(failure).__name__}: {failure}")
    except asyncio.TimeoutError:
        raise RunFailure("the robots did not stop at the end of the run") from None
    finally:
        for r in robots:
            r.stop()
            r.log.close()
        for s in socks:
            s.close()
        loop.close()
