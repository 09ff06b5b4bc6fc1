"""What hosting costs: a protocol's events through ``ProtocolHost`` against the protocol alone.

One harness run records every robot's events (8 robots, complete graph, 120 s of noisy predictions);
each robot's event list is then replayed into a fresh instance twice, timed in CPU seconds: bare
(``protocol.handle(local, event)`` and nothing else) and hosted (``ProtocolHost.handle(event)``:
local time, action checks, timers into a heap, broadcasts and belief views to their ports, as in the
simulator). ``x bare`` is the hosted time over the bare time, medians of the repeats, same run.

    python benchmarks/bench_host.py [--repeats N] [--json PATH]
"""

from __future__ import annotations

import argparse
import heapq
import json
import statistics
import time

from syncsbc.host import ProtocolHost
from syncsbc.protocols.registry import make_stack
from syncsbc.testing import Harness, complete, noisy_predictions

N, M, HORIZON_S = 8, 3, 120.0


class _ReplayTime:
    """A scheduler whose clock is set to each recorded event's time; deferred calls go onto a heap."""

    def __init__(self) -> None:
        self.t = 0.0
        self.heap: list = []
        self.order = 0

    def now(self) -> float:
        return self.t

    def call_later(self, delay_s, fn) -> None:
        self.order += 1
        heapq.heappush(self.heap, (self.t + delay_s, self.order, fn))


def record(stack: str) -> list[list]:
    robots = [make_stack({"stack": stack}, i, M) for i in range(N)]
    trace = Harness(robots, complete(N), predictions=noisy_predictions(1, M), record_events=True).run(HORIZON_S)
    return trace.events


def bare(stack: str, logs) -> float:
    robots = [make_stack({"stack": stack}, i, M) for i in range(N)]
    c0 = time.process_time()
    for robot, log in zip(robots, logs):
        handle = robot.handle
        for t, event in log:
            handle(t, event)
    return time.process_time() - c0


def hosted(stack: str, logs) -> float:
    clock = _ReplayTime()
    rows: list = []
    hosts = [
        ProtocolHost(make_stack({"stack": stack}, i, M), scheduler=clock, broadcast=rows.append,
                     on_sync=lambda r, t, s: None, on_view=lambda r, t, v: rows.append(v))
        for i in range(N)
    ]
    for h in hosts:
        h.booted = True  # the logs start with Started; replay it through handle like every other event
    c0 = time.process_time()
    for host, log in zip(hosts, logs):
        handle = host.handle
        for t, event in log:
            clock.t = t
            handle(event)
    return time.process_time() - c0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", help="write results here")
    args = ap.parse_args()
    rows = []
    print(f"{'stack':8} {'events':>7} {'bare us/ev':>11} {'hosted us/ev':>13} {'x bare':>7}")
    for stack in ("esb", "esi", "pure_sh"):
        logs = record(stack)
        events = sum(len(log) for log in logs)
        b = statistics.median(bare(stack, logs) for _ in range(args.repeats))
        h = statistics.median(hosted(stack, logs) for _ in range(args.repeats))
        row = {"stack": stack, "events": events, "bare_us": 1e6 * b / events, "hosted_us": 1e6 * h / events,
               "hosted_over_bare": h / b}
        rows.append(row)
        print(f"{stack:8} {events:7d} {row['bare_us']:11.2f} {row['hosted_us']:13.2f} {row['hosted_over_bare']:7.2f}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)


if __name__ == "__main__":
    main()
