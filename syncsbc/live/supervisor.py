"""Process mode: one OS process per robot, started, killed, restarted and always stopped from here.

The supervisor starts ``python -m syncsbc.live.robot`` for every robot, hands each its plan and its
bound socket (an inherited file descriptor), waits until all are ready and gives them one common
start instant. During the run it carries out the scenario's robot crashes as real faults: SIGKILL
at the crash time, a new process (the next incarnation, with or without the state the robot
checkpointed) at the restart time. That process is started and loaded with the others before the run
and waits for its go, so a restart takes no interpreter start-up. It stops the run itself: each robot ends at the run's duration;
one still alive a few seconds later gets SIGTERM, then SIGKILL. Whatever happens (a robot that exits
with an error, Ctrl-C, an exception here) every process it started is stopped and reaped before
:meth:`Supervisor.run` returns or raises, and each child also dies with this process (Linux
``PR_SET_PDEATHSIG``), so a live run leaves no process behind.
"""

from __future__ import annotations

import selectors
import subprocess
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..errors import RunFailure
from ..net.faults import CrashEvent
from .log import read_log
from .robot import RobotPlan

READY_TIMEOUT_S = 120.0  #: real seconds a robot process may take to start (imports on a loaded machine)
END_GRACE_S = 5.0  #: real seconds after the run's end before a robot still running gets SIGTERM
TERM_GRACE_S = 2.0  #: then real seconds before SIGKILL
POLL_S = 0.02  #: real seconds between two looks at the children and the fault schedule


@dataclass
class Child:
    robot: int
    incarnation: int
    proc: subprocess.Popen
    killed: bool = False  #: SIGKILLed by the fault schedule


@dataclass
class Supervisor:
    """Run ``plans`` (one per robot, ``t0`` unset) on ``socks`` bound at ``address``/``ports``."""

    plans: list[RobotPlan]
    socks: list
    address: str
    ports: list[int]
    crash_events: list[CrashEvent]
    scale: float
    duration_s: float
    work_dir: Path
    children: dict[int, Child] = field(default_factory=dict)
    faults: list[tuple[float, int, str]] = field(default_factory=list)  #: (run time s, robot, crash | restart)
    pids: list[int] = field(default_factory=list)  #: every process started, in order
    procs: list = field(default_factory=list)  #: every process started (stopped and reaped at the end)
    standby: dict = field(default_factory=dict)  #: (robot, restart number) -> a loaded process waiting to go
    t0: float = 0.0
    startup_s: float | None = None  #: real seconds from the first spawn until every process was ready

    # ------------------------------------------------------------------ processes

    def _spawn(self, plan: RobotPlan, sock=None) -> Child:
        """Start a robot process and hand it its plan (and ``sock``; a restart without one binds at its go)."""
        err = (self.work_dir / f"robot-{plan.robot}.err").open("a", encoding="utf-8")
        plan = replace(plan, fd=sock.fileno() if sock is not None else None)
        proc = subprocess.Popen(
            [sys.executable, "-m", "syncsbc.live.robot"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=err,
            pass_fds=(sock.fileno(),) if sock is not None else (), text=True, bufsize=1,
        )
        err.close()
        self.pids.append(proc.pid)
        self.procs.append(proc)
        proc.stdin.write(plan.to_json() + "\n")
        proc.stdin.flush()
        return Child(plan.robot, plan.incarnation, proc)

    def _await_ready(self, children: list[Child]) -> None:
        sel = selectors.DefaultSelector()
        for c in children:
            sel.register(c.proc.stdout, selectors.EVENT_READ, c)
        waiting = set(id(c) for c in children)
        deadline = time.monotonic() + READY_TIMEOUT_S
        try:
            while waiting:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise RunFailure(f"{len(waiting)} robot process(es) did not start within {READY_TIMEOUT_S:g} s")
                for key, _ in sel.select(timeout=min(left, 1.0)):
                    c = key.data
                    line = c.proc.stdout.readline()
                    if line.strip() != "ready":
                        raise RunFailure(f"robot {c.robot}'s process failed to start: {self._why(c)}")
                    waiting.discard(id(c))
                    sel.unregister(c.proc.stdout)
        finally:
            sel.close()

    def _why(self, c: Child) -> str:
        for rec in read_log(self.work_dir / f"robot-{c.robot}.jsonl"):
            if rec[0] == "fail":
                return rec[2]
        path = self.work_dir / f"robot-{c.robot}.err"
        text = path.read_text(encoding="utf-8").strip().splitlines() if path.is_file() else []
        return text[-1] if text else f"exit code {c.proc.poll()}"

    def now(self) -> float:
        return (time.monotonic() - self.t0) * self.scale

    # ------------------------------------------------------------------ the run

    def run(self) -> None:
        """Start every robot (and, loaded ahead, the processes that will restart crashed ones), carry out
        the crash schedule, stop at the end; RunFailure if a robot failed."""
        try:
            spawned = time.monotonic()
            first = [self._spawn(p, s) for p, s in zip(self.plans, self.socks)]
            self.children = {c.robot: c for c in first}
            restarts: dict[int, int] = {}
            for ev in sorted(self.crash_events, key=lambda e: (e.time_s, e.crashed, e.robot)):
                if not ev.crashed and ev.time_s < self.duration_s:
                    k = restarts[ev.robot] = restarts.get(ev.robot, 0) + 1
                    plan = replace(self.plans[ev.robot], incarnation=k, keep_state=ev.keep_state)
                    self.standby[(ev.robot, k)] = self._spawn(plan)
            self._await_ready(first + list(self.standby.values()))
            self.startup_s = time.monotonic() - spawned
            for s in self.socks:
                s.close()  # the children hold them now; a restarted robot binds its port afresh
            self.t0 = time.monotonic() + 0.2
            for c in first:
                c.proc.stdin.write(f"{self.t0!r}\n")
                c.proc.stdin.close()
            self._supervise()
        finally:
            self.stop_all()

    def _supervise(self) -> None:
        pending = sorted(self.crash_events, key=lambda e: (e.time_s, e.crashed, e.robot))
        end_real = self.t0 + self.duration_s / self.scale
        while time.monotonic() < end_real + END_GRACE_S:
            now = self.now()
            while pending and pending[0].time_s <= now and pending[0].time_s < self.duration_s:
                self._fault(pending.pop(0))
            running = 0
            for c in self.children.values():
                rc = c.proc.poll()
                if rc is None:
                    running += 1
                elif rc != 0 and not c.killed:
                    raise RunFailure(f"robot {c.robot} stopped at t={self.now():.3f} s: {self._why(c)}")
            if running == 0 and time.monotonic() >= end_real:
                return
            time.sleep(POLL_S)

    def _fault(self, ev: CrashEvent) -> None:
        c = self.children.get(ev.robot)
        if ev.crashed:
            if c is not None and c.proc.poll() is None:
                c.killed = True
                c.proc.kill()
                c.proc.wait()
                self.faults.append((self.now(), ev.robot, "crash"))
            return
        child = self.standby.pop((ev.robot, c.incarnation + 1), None) if c is not None and c.killed else None
        if child is None:
            return
        child.proc.stdin.write(f"{self.t0!r}\n")  # go: it binds the robot's port and restarts now
        child.proc.stdin.close()
        self.children[ev.robot] = child
        self.faults.append((self.now(), ev.robot, "restart"))

    def stop_all(self) -> None:
        """Stand down the waiting processes, SIGTERM every child still running, SIGKILL after a grace,
        and reap them all."""
        for c in self.standby.values():
            if c.proc.stdin is not None and not c.proc.stdin.closed:
                try:
                    c.proc.stdin.close()  # no go: it exits
                except OSError:
                    pass
        for p in self.procs:
            if p.poll() is None:
                p.terminate()
        deadline = time.monotonic() + TERM_GRACE_S
        for p in self.procs:
            try:
                p.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
            for stream in (p.stdin, p.stdout):
                if stream is not None and not stream.closed:
                    try:
                        stream.close()
                    except OSError:
                        pass

    def report(self) -> dict:
        """What live.json records of the processes."""
        return {"pids": self.pids, "faults": [list(f) for f in self.faults], "startup_s": self.startup_s}

