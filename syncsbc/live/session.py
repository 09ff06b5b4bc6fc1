"""A live run from start to finish: check, record, bind, run the robots, merge, write the run directory.

:func:`run_live` is what ``syncsbc live`` calls. The scenario is first simulated once (the
recording, ``OUT/recorded/``: physics and classifier run there, never live) unless a recording is
given; then every robot runs its stack in real time (``time_scale`` k: k times faster) for the
scenario's duration, exchanging datagrams on loopback, its neighbourhood from the recording's robots.csv
replayed in real time (``neighbours='trace'``) or fixed at the placement (``'placement'``), its
predictions the recorded classifier output. The robots' logs (``OUT/live/``) are merged into the run
directory ``OUT``, and (``check``) each robot's events are replayed through the conformance kit's
checks (:mod:`.invariants`).
"""

from __future__ import annotations

import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.classes import CLASSES
from ..core.rng import RandomStreams
from ..errors import UserError
from ..net.faults import FaultTimeline
from ..scenario import Scenario
from .inprocess import run_in_process
from .merge import Merged, merge
from .ports import bind_all, loopback
from .radio import unsupported
from .recording import Recording
from .robot import RobotPlan
from .rundir import write_live_run
from .supervisor import Supervisor

MODES = ("processes", "asyncio")
NEIGHBOURS = ("trace", "placement")
MAX_SCALE = 20.0  #: fastest time scale accepted (timers of a few ms would drown in scheduling jitter)


@dataclass
class LiveOptions:
    """How to run live: ``mode`` (a process per robot, or one asyncio process), the loopback
    ``address``, ``port_base`` (0: ports the system picks), ``time_scale`` (k times real time),
    ``neighbours`` ('trace' or 'placement') and ``recording`` (an existing one, or None to record)."""

    mode: str = "processes"
    address: str = "127.0.0.1"
    port_base: int = 0
    time_scale: float = 1.0
    neighbours: str = "trace"
    recording: Path | None = None
    check: bool = True  #: replay every robot's events through the kit's checks (live.json's ``invariants``)


@dataclass
class LiveRun:
    path: Path
    merged: Merged
    wall_s: float
    live: dict


def check_options(scenario: Scenario, options: LiveOptions) -> str:
    """The loopback address to use; UserError naming the option or field live mode cannot take."""
    if options.mode not in MODES:
        raise UserError(f"unknown mode {options.mode!r}; use one of {', '.join(MODES)}", source="--mode")
    if options.neighbours not in NEIGHBOURS:
        raise UserError(f"unknown neighbourhood {options.neighbours!r}; use one of {', '.join(NEIGHBOURS)}",
                        source="--neighbours")
    if not 0 < options.time_scale <= MAX_SCALE:
        raise UserError(f"time scale {options.time_scale:g} is outside (0, {MAX_SCALE:g}]", source="--time-scale")
    problem = unsupported(scenario.network)
    if problem:
        raise UserError(problem, source="scenario")
    if str(scenario.protocol.stack).lower() == "none":
        raise UserError("live mode runs a protocol stack; this scenario has none", source="protocol.stack")
    return loopback(options.address)


def _recording(scenario: Scenario, out: Path, options: LiveOptions) -> Recording:
    if options.recording is None:
        rec_dir = out / "recorded"
        if rec_dir.exists():
            shutil.rmtree(rec_dir)
        from .record import record  # the simulator: imported only to record

        record(scenario, rec_dir)
        return Recording(rec_dir)
    rec = Recording(options.recording)
    s = rec.summary
    if (s.robots, s.seed, s.duration_s) != (scenario.robots.count, scenario.seed, float(scenario.duration_s)):
        raise UserError(f"recorded with {s.robots} robots, seed {s.seed}, {s.duration_s:g} s; the scenario has "
                        f"{scenario.robots.count}, {scenario.seed}, {scenario.duration_s:g} s", source=str(rec.path))
    return rec


def run_live(scenario: Scenario, out_dir: str | Path, options: LiveOptions, search_dirs: tuple[str, ...] = ()) -> LiveRun:
    """Run ``scenario`` live into the run directory ``out_dir`` (see the module docstring)."""
    address = check_options(scenario, options)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rec = _recording(scenario, out, options)
    work = out / "live"
    if work.exists():
        shutil.rmtree(work)
    work.mkdir()
    n = scenario.robots.count
    streams = RandomStreams(scenario.seed)
    jitter = scenario.control.boot_jitter_s
    boots = streams.generator("boot").uniform(0.0, jitter, n) if jitter > 0 else np.zeros(n)  # as simulated
    timeline = FaultTimeline(scenario.faults, n, RandomStreams(scenario.seed))
    keep = {ev.robot for ev in timeline.crash_events if not ev.crashed and ev.keep_state}
    socks = bind_all(address, n, options.port_base)
    ports = [s.getsockname()[1] for s in socks]
    data = scenario.model_dump(mode="json")
    plans = [
        RobotPlan(robot=i, scenario=data, search_dirs=list(search_dirs), recording=str(rec.path), work_dir=str(work),
                  addresses=[[address, p] for p in ports], t0=0.0, scale=float(options.time_scale),
                  duration_s=float(scenario.duration_s), boot_s=float(boots[i]),
                  fixed_positions=options.neighbours == "placement",
                  checkpoint=options.mode == "processes" and i in keep)
        for i in range(n)
    ]
    started = time.perf_counter()
    sup = None
    if options.mode == "processes":
        sup = Supervisor(plans, socks, address, ports, timeline.crash_events, float(options.time_scale),
                         float(scenario.duration_s), work)
        sup.run()
    else:
        run_in_process(plans, socks, timeline.crash_events, float(options.time_scale), float(scenario.duration_s))
    wall = time.perf_counter() - started
    merged = merge(work, n, len(CLASSES), float(scenario.duration_s), float(options.time_scale),
                   sup.faults if sup is not None else None)
    live = {
        "mode": options.mode, "time_scale": float(options.time_scale), "neighbours": options.neighbours,
        "address": address, "ports": ports, "recording": str(rec.path), "wall_s": wall,
        "processes": sup.report() if sup is not None else None,
        "faults": [list(f) for f in merged.faults],
        "datagrams": merged.datagrams, "lost_on_wire": merged.lost_on_wire,
        "robots_ended": merged.ended, "failures": [list(f) for f in merged.failures],
    }
    if options.check:
        from ..protocols.registry import make_stack
        from .invariants import check_logs

        m = len(CLASSES)
        live["invariants"] = check_logs(work, n, lambda r: make_stack(scenario.protocol, r, m), m).to_json()
    path = write_live_run(out, scenario, rec, merged, wall, live)
    return LiveRun(path, merged, wall, live)
