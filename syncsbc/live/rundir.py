"""A live run's run directory: the files of a simulated run, so plot, view and RunDir read it unchanged.

The merged journal and belief log go through the pipeline's own result writing
(``syncsbc.pipeline.results.add_onboard_results``: messages.csv, beliefs.csv and summary.json's
``protocol``, ``messages``, ``sync``, ``groups`` and ``robot_faults`` blocks), on a result whose
physical part is the recording's: its metrics.csv, robots.csv (the replayed motion), tof.npz and
segments (t_GT). Times are run seconds since the live run's start. ``live.json`` adds what only a live
run has: the mode, time scale, addresses, processes, faults carried out and the journal's datagrams.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from ..core.classes import CLASSES
from ..pipeline.results import add_onboard_results
from ..scenario import Scenario
from ..sim.result import RunResult, Segment
from .merge import Merged
from .recording import Recording

LIVE_JSON = "live.json"


def write_live_run(out_dir: str | Path, scenario: Scenario, recording: Recording, merged: Merged, wall_s: float,
                   live: dict) -> Path:
    """Write the run directory of a live run of ``scenario`` replaying ``recording``; returns its path."""
    summary = copy.deepcopy(recording.summary)
    summary.wall_time_s = float(wall_s)
    summary.real_time_factor = float(scenario.duration_s / wall_s) if wall_s > 0 else None
    summary.robot_faults = None
    if getattr(summary, "wall_s", None) is not None:
        summary.wall_s = None  # the recording's wall-time breakdown is the simulator's; live.json times the live run
    segments = [Segment(s.behavior, s.controller, s.step, s.start_s, s.end_s, s.t_gt_s) for s in summary.segments]
    metrics = np.loadtxt(recording.path / "metrics.csv", delimiter=",", skiprows=1, ndmin=2)
    result = RunResult(scenario=scenario, summary=summary, metrics=metrics, robots=recording.robots, tof=[],
                       segments=segments)
    onboard = SimpleNamespace(medium=SimpleNamespace(journal=merged.journal), log=merged.beliefs, classes=CLASSES,
                              n=scenario.robots.count)
    add_onboard_results(result, onboard, scenario)
    tof = recording.path / "tof.npz"
    if scenario.output.tof_stream and tof.is_file():
        result.extra_files["tof.npz"] = tof.read_bytes()
    result.extra_files[LIVE_JSON] = (json.dumps(live, indent=2) + "\n").encode("utf-8")
    return result.write(out_dir)
