"""A run's fault windows, for every figure and page that shades them.

From scenario.yaml's ``faults`` (partitions, one-way cuts, blackouts, isolations) and summary.json's
``robot_faults`` log (crash and restart times, which name the robot even for ``robot: random``).
"""

from __future__ import annotations

from typing import Any

from .rundir import RunDir

#: One colour per fault kind (plots and the viewer), and how a legend names it.
FAULT_COLORS = {"partition": "#9467bd", "one_way": "#e377c2", "blackout": "#7f7f7f", "isolate": "#8c564b", "crash": "#17becf"}
FAULT_NAMES = {"partition": "partition", "one_way": "one-way cut", "blackout": "radio off", "isolate": "isolated", "crash": "crashed"}


def fault_windows(run: RunDir) -> list[dict[str, Any]]:
    """Fault windows from scenario.yaml's ``faults`` (and summary.json's crash log): kind, start_s, end_s,
    robots (those it touches; empty: every robot), label."""
    faults = run.scenario.get("faults") or {}
    end_run = run.duration_s
    out: list[dict[str, Any]] = []

    def window(f: dict) -> tuple[float, float]:
        start = float(f.get("start_s") or 0.0)
        d = f.get("duration_s")
        return start, (end_run if d is None else start + float(d))

    for f in faults.get("partitions") or []:
        start, end = window(f)
        groups = [list(map(int, g)) for g in f.get("groups") or []]
        one_way = f.get("direction") == "one_way"
        label = ("one-way cut " if one_way else "partition ") + " | ".join(_span(g) for g in groups)
        if sum(len(g) for g in groups) < int(run.summary.robots or 0):
            label += " | the rest"
        out.append({"kind": "one_way" if one_way else "partition", "start_s": start, "end_s": end,
                    "robots": sorted({r for g in groups for r in g}), "groups": groups, "label": label})
    for f in faults.get("blackouts") or []:
        start, end = window(f)
        robots = list(map(int, f.get("robots") or []))
        out.append({"kind": "blackout", "start_s": start, "end_s": end, "robots": robots,
                    "label": f"radio off: robot {_span(robots)}"})
    for f in faults.get("isolate") or []:
        start, end = window(f)
        r = f.get("robot")
        robots = [int(r)] if isinstance(r, int) else []
        out.append({"kind": "isolate", "start_s": start, "end_s": end, "robots": robots,
                    "label": f"isolated: robot {r}"})
    # crashes: the log in summary.json names the robot even for robot: random
    log = run.summary.robot_faults or []
    down: dict[int, float] = {}
    crashes = []
    for e in sorted(log, key=lambda e: e.time_s):
        if e.event == "crash":
            down[e.robot] = float(e.time_s)
        elif e.event == "restart" and e.robot in down:
            crashes.append((e.robot, down.pop(e.robot), float(e.time_s)))
    crashes += [(r, t0, end_run) for r, t0 in down.items()]
    if not log:
        for f in faults.get("crashes") or []:
            if isinstance(f.get("robot"), int):
                t0 = float(f.get("at_s") or 0.0)
                d = f.get("restart_after_s")
                crashes.append((int(f["robot"]), t0, end_run if d is None else t0 + float(d)))
    for r, t0, t1 in sorted(crashes, key=lambda c: c[1]):
        out.append({"kind": "crash", "start_s": t0, "end_s": t1, "robots": [r], "label": f"robot {r} crashed"})
    return out


def _span(robots: list[int]) -> str:
    """[0, 1, 2, 3, 7] -> '0-3, 7'."""
    parts, rs = [], sorted(robots)
    i = 0
    while i < len(rs):
        j = i
        while j + 1 < len(rs) and rs[j + 1] == rs[j] + 1:
            j += 1
        parts.append(str(rs[i]) if i == j else f"{rs[i]}-{rs[j]}")
        i = j + 1
    return ", ".join(parts)
