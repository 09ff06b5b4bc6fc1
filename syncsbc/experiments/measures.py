"""Per-run measures of the paper's experiments (seconds, fractions or message counts), keyed by identifier.

A :class:`Run` is one finished run of an experiment: its results-store record (with the typed
:class:`~syncsbc.measure.summary.Summary`), its resolved scenario and, when the experiment keeps them,
its run directory. Delta has one definition here: a run in which some robot never concluded is
*censored* and scored with those robots at the end of the run (:func:`delta_or_end_s`, also when no
robot concluded); :func:`censored` flags it, and every table counts the censored runs. :data:`MEASURES` lists, per figure kind, the :class:`Measure` columns of the report's
table: an identifier, the column's label, the per-run function and the digits it is shown with.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..measure.summary import Summary

STACK, CTRL, RULES = "protocol.stack", "behavior.schedule.0.controller", "protocol.rules"
RULE_SETS = ("ours", "authors")  #: the rule sets a built-in stack comes in (protocol.rules), ours first


def _num(value: Any) -> float:
    return float("nan") if value is None else float(value)


@dataclass
class Run:
    """One finished run of an experiment: its store ``record``, resolved ``scenario`` and run ``dir``
    (None unless the experiment keeps run directories)."""

    record: dict[str, Any]
    scenario: dict[str, Any]
    dir: Path | None

    @cached_property
    def summary(self) -> Summary:
        return Summary.from_json(self.record["summary"], source=f"run {self.record.get('id', '?')}")

    @property
    def params(self) -> dict[str, Any]:
        return self.record["params"]


def stack_of(run: Run) -> str:
    """The run's protocol stack: its varied parameter, else its scenario's."""
    if STACK in run.params:
        return str(run.params[STACK])
    return str((run.scenario.get("protocol") or {}).get("stack", ""))


def rules_of(run: Run) -> str:
    """The run's rule set (``protocol.rules``): its varied parameter, else its scenario's, else ours."""
    if RULES in run.params:
        return str(run.params[RULES])
    return str((run.scenario.get("protocol") or {}).get("rules") or RULE_SETS[0])


def t_gt_s(run: Run) -> float:
    """When the run's metrics entered their bands (s); NaN without."""
    return _num(run.summary.t_gt_s)


def delta_s(run: Run) -> float:
    """Sync delay Delta of the run as summary.json has it (s); NaN when no robot concluded. Tables, figures
    and claims score :func:`delta_or_end_s` instead, so that no run drops out of a mean."""
    sync = run.summary.sync
    return _num(sync.delta_s if sync is not None else None)


def delta_or_end_s(run: Run) -> float:
    """Delta (s) with every robot that never concluded at the end of the run (as summary.json's
    ``delta_s``), and the time from t_GT to the end of the run when no robot concluded: the worst a run
    can score, so that a swarm that never synchronized does not drop out of a mean. NaN without t_GT
    (nothing to synchronize on)."""
    d = delta_s(run)
    if math.isfinite(d):
        return d
    t_gt = run.summary.t_gt_s
    if t_gt is None:
        return float("nan")
    return float(run.scenario["duration_s"]) - float(t_gt)


def censored(run: Run) -> float:
    """1.0 when some robot never concluded (its Delta is then a lower bound, scored at the end of the
    run), 0.0 when every robot did; NaN without a sync block."""
    sync = run.summary.sync
    if sync is None or not sync.n_robots:
        return float("nan")
    return float(sync.concluded < sync.n_robots)


def authors_delta_s(run: Run) -> float:
    """Delta by the authors' rule (s): latest conclusion times, over the robots that hold the true class
    at the end only (summary ``sync.authors``); NaN when none does, so such a run drops out, as theirs."""
    authors = run.summary.sync.authors if run.summary.sync is not None else None
    return _num(authors.delta_s if authors is not None else None)


def authors_messages(run: Run) -> float:
    """Messages by the authors' rule: every robot's messages until that robot concluded, summed."""
    authors = run.summary.sync.authors if run.summary.sync is not None else None
    counts = authors.messages_until_concluded if authors is not None else None
    return float(sum(counts.values())) if counts is not None else float("nan")


def messages_until_convergence(run: Run) -> float:
    """Messages of every kind sent until the last robot concluded (until the end if not all did)."""
    sync = run.summary.sync
    counts = sync.messages_until_convergence if sync is not None else None
    return float(sum(counts.values())) if counts else float("nan")


def messages_sent(run: Run) -> float:
    """Messages sent in the whole run."""
    messages = run.summary.messages
    if messages is None:
        raise ValueError(f"run {run.record.get('id', '?')} has no messages block")
    return float(messages.sent)


def concluded_fraction(run: Run) -> float:
    """Fraction of robots that concluded on the true behavior after t_GT."""
    sync = run.summary.sync
    if sync is None or not sync.n_robots:
        return float("nan")
    return float(sync.concluded) / sync.n_robots


def formation_error_s(run: Run) -> float:
    """Mean over robots of |t_i^b - t_GT| (s); a robot that never formed the belief counts t_end - t_GT.

    NaN when the run has no t_GT."""
    from .tune import belief_cost

    cost = belief_cost(run.summary, early_weight=1.0, miss_penalty_s=0.0)
    return cost.total / cost.robots if cost.robots else float("nan")


def early_fraction(run: Run) -> float:
    """Fraction of robots whose first belief formed before t_GT (a false early belief)."""
    from .tune import belief_cost

    cost = belief_cost(run.summary, early_weight=1.0, miss_penalty_s=0.0)
    return cost.early / cost.robots if cost.robots else float("nan")


def belief_spread_s(run: Run) -> float:
    """Latest minus earliest first correct internal belief t_b over the robots that formed one (s)."""
    sync = run.summary.sync
    t_b = [t for t in (sync.t_b if sync is not None and sync.t_b else []) if t is not None]
    return float(max(t_b) - min(t_b)) if len(t_b) > 1 else float("nan")


def groups_mean(run: Run) -> float:
    """Mean number of radio groups (connected components at the nominal radius) after t_GT."""
    groups = run.summary.groups
    return _num(groups.mean if groups is not None else None)


def switch_deltas(summary: Summary, n_steps: int) -> list[float]:
    """Delta (s) of each switch of an ``n_steps`` schedule: max - min of the robots' first switch times into
    step k = 1 .. n_steps - 1 (summary ``switches``).

    A robot that never switched enters at the end of the run (a lower bound, as for Delta); a switch no
    robot made is NaN."""
    n = summary.sync.n_robots
    end = float(summary.segments[-1].end_s)
    out = []
    for step in range(1, n_steps):
        first: dict[int, float] = {}
        for s in summary.switches:
            if s.step == step and s.robot not in first:
                first[s.robot] = float(s.time_s)
        if not first:
            out.append(float("nan"))
            continue
        times = list(first.values()) + [end] * (n - len(first))
        out.append(max(times) - min(times))
    return out


def switched_fraction(summary: Summary, step: int) -> float:
    """Fraction of robots that switched into schedule step ``step``."""
    robots = {s.robot for s in summary.switches if s.step == step}
    return len(robots) / summary.sync.n_robots


def anomaly_series(run_dir: str | Path, bin_s: float = 5.0) -> tuple[np.ndarray, dict[int, np.ndarray]]:
    """Per-robot anomaly likelihood from a run's beliefs.csv, averaged in bins of ``bin_s`` seconds.

    Returns (bin centres in s, {robot: mean likelihood per bin (NaN where the robot logged nothing)})."""
    times, robots, values = [], [], []
    with open(Path(run_dir) / "beliefs.csv", newline="") as fh:
        for row in csv.DictReader(fh):
            times.append(float(row["time_s"]))
            robots.append(int(row["robot"]))
            values.append(float(row["anomaly"]))
    t, r, v = np.asarray(times), np.asarray(robots), np.asarray(values)
    edges = np.arange(0.0, (t.max() if len(t) else 0.0) + bin_s, bin_s)
    centres = edges[:-1] + bin_s / 2 if len(edges) > 1 else np.zeros(0)
    idx = np.clip(np.digitize(t, edges) - 1, 0, max(len(centres) - 1, 0))
    series = {}
    for robot in sorted(set(r.tolist())):
        mine = r == robot
        sums = np.bincount(idx[mine], weights=v[mine], minlength=len(centres))
        counts = np.bincount(idx[mine], minlength=len(centres))
        with np.errstate(invalid="ignore", divide="ignore"):
            series[robot] = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
    return centres, series


def anomalous_robots(scenario: dict[str, Any]) -> list[int]:
    """Robots the scenario's ``behavior.overrides`` make anomalous (halted or on another controller)."""
    out: set[int] = set()
    for o in scenario["behavior"].get("overrides") or []:
        out.update(int(i) for i in o["robots"])
    return sorted(out)


def anomaly_final(run: Run, anomalous: bool) -> float:
    """Mean anomaly likelihood over the last quarter of the run: of the anomalous robots (mean over them),
    or of the normal ones (the highest robot). NaN without a run directory."""
    if run.dir is None or not (run.dir / "beliefs.csv").is_file():
        return float("nan")
    centres, series = anomaly_series(run.dir)
    if len(centres) == 0:
        return float("nan")
    late = centres >= 0.75 * float(run.scenario["duration_s"])
    bad = set(anomalous_robots(run.scenario))
    vals = [float(np.nanmean(v[late])) if np.isfinite(v[late]).any() else 0.0
            for robot, v in series.items() if (robot in bad) == anomalous]
    if not vals:
        return float("nan")
    return float(np.mean(vals)) if anomalous else float(np.max(vals))


def anomalous_belief(run: Run) -> float:
    """Mean over the anomalous robots, last quarter of the run, of their own smoothed prediction P for the
    swarm's behavior (the first schedule step's). NaN without a run directory."""
    if run.dir is None or not (run.dir / "beliefs.csv").is_file():
        return float("nan")
    behavior = run.summary.behavior
    bad = set(anomalous_robots(run.scenario))
    late = 0.75 * float(run.scenario["duration_s"])
    vals = []
    with open(run.dir / "beliefs.csv", newline="") as fh:
        for row in csv.DictReader(fh):
            if int(row["robot"]) in bad and float(row["time_s"]) >= late and f"P_{behavior}" in row:
                vals.append(float(row[f"P_{behavior}"]))
    return float(np.mean(vals)) if vals else float("nan")


def first_prediction_s(scenario: dict[str, Any]) -> float:
    """When a robot's first classifier window is full, s after its boot: window samples / sensor rate.
    (The default window, 600 samples, is also the bundled checkpoint's.)"""
    from ..scenario.classifier import DEFAULT_WINDOW

    if "classifier" not in scenario or "sensor" not in scenario:
        return float("nan")
    window = scenario["classifier"].get("window") or DEFAULT_WINDOW
    return float(window) / float(scenario["sensor"]["rate_hz"])


def _steps(run: Run) -> int:
    return len(run.scenario["behavior"]["schedule"])


@dataclass(frozen=True)
class Measure:
    """One column of an experiment's table: identifier, label (the column head), per-run function, digits."""

    id: str
    label: str
    fn: Callable[[Run], float]
    digits: int = 2
    count: bool = False  #: a 0/1 flag per run, shown as how many runs of the group have it ("k/n")


def _measures(*items: Measure) -> dict[str, Measure]:
    return {m.id: m for m in items}


MSGS_SENT = Measure("msgs_sent", "msgs sent", messages_sent, 0)

#: Measures per figure kind: identifier -> Measure, in the table's column order.
MEASURES: dict[str, dict[str, Measure]] = {
    "stage1": _measures(Measure("formation_error", "|t_b - t_GT| (s)", formation_error_s),
                        Measure("early_fraction", "early fraction", early_fraction, 3)),
    "stage2": _measures(Measure("t_gt", "t_GT (s)", t_gt_s),
                        Measure("delta", "Delta (s; censored: to the end)", delta_or_end_s),
                        Measure("censored", "censored", censored, count=True),
                        Measure("concluded", "concluded", concluded_fraction, 3),
                        Measure("msgs_until_conv", "msgs until conv.", messages_until_convergence, 0), MSGS_SENT,
                        Measure("radio_groups", "radio groups", groups_mean),
                        Measure("authors_delta", "Delta, authors' measure (s)", authors_delta_s),
                        Measure("authors_msgs", "msgs, authors' measure", authors_messages, 0)),
    "switching": _measures(
        Measure("delta_switch_1", "Delta switch 1 (s)", lambda r: switch_deltas(r.summary, _steps(r))[0]),
        Measure("delta_switch_2", "Delta switch 2 (s)", lambda r: switch_deltas(r.summary, _steps(r))[1]),
        Measure("switched_1", "switched 1", lambda r: switched_fraction(r.summary, 1), 3),
        Measure("switched_2", "switched 2", lambda r: switched_fraction(r.summary, 2), 3),
        Measure("censored", "censored", lambda r: float(any(switched_fraction(r.summary, k) < 1
                                                            for k in range(1, _steps(r)))), count=True), MSGS_SENT),
    "anomaly": _measures(Measure("anomalous_final", "anomalous robots, last quarter", lambda r: anomaly_final(r, True), 3),
                         Measure("normal_final", "highest normal robot, last quarter",
                                 lambda r: anomaly_final(r, False), 3)),
}
MEASURES["size_radius"] = MEASURES["network"] = MEASURES["stage2"]


def functions(measures: dict[str, Measure]) -> dict[str, Callable[[Run], float]]:
    """{id: per-run function} of ``measures`` (for :func:`~syncsbc.experiments.stats.table`)."""
    return {k: m.fn for k, m in measures.items()}
