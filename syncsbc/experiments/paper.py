"""The paper's experiments by name: which sweep file, how ``--quick`` shrinks it, how runs are scored.

Each :class:`Experiment` names a sweep file in ``scenarios/paper/`` and the per-run measures it is read
by (seconds, fractions or message counts). :func:`build_sweep` expands it (quick or full) through the
sweep engine, :func:`run_experiment` runs it into a results store, and :func:`table` groups its runs by
the varied parameters (seeds pooled) into mean and standard error. :data:`CLAIMS` judges each claim of
REFERENCE.md "Paper results to reproduce" from those runs.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .sweep import Sweep, SweepFile, expand, read_run_set

#: Where the sweep files live: the repository's ``scenarios/paper`` (the package is installed editable).
PAPER_DIR = Path(__file__).resolve().parents[2] / "scenarios" / "paper"


@dataclass(frozen=True)
class Quick:
    """How ``--quick`` shrinks an experiment: ``seeds``, extra fixed overrides, replaced grid axes."""

    seeds: int | list[int] = 1
    set: dict[str, Any] = field(default_factory=dict)
    grid: dict[str, list[Any]] = field(default_factory=dict)


@dataclass(frozen=True)
class Experiment:
    """A named paper (or beyond-the-paper) experiment."""

    name: str
    file: str  #: sweep file name in PAPER_DIR
    title: str
    figure: str  #: which figure report.py draws: stage1, stage2, size_radius, switching, anomaly, network
    quick: Quick = field(default_factory=Quick)
    keep_runs: bool = False  #: the measures need the run directories (beliefs.csv)
    paper: bool = True  #: False for our own experiments beyond the paper
    group: tuple[str, ...] = ()  #: the varied keys the report's table groups by (default: all; others pooled)
    about: str = ""  #: a sentence under the title: what the experiment is for (a diagnostic names the claim)

    @property
    def path(self) -> Path:
        return PAPER_DIR / self.file


ORACLE = {"classifier.model": "oracle"}

EXPERIMENTS: dict[str, Experiment] = {e.name: e for e in [
    Experiment("stage1", "stage1.yaml", "Stage 1: belief-formation delay against t_GT", "stage1",
               Quick(1, ORACLE)),
    Experiment("stage1-tuned", "stage1-tuned.yaml", "Stage 1 with parameters tuned by syncsbc tune", "stage1",
               Quick(1, ORACLE)),
    Experiment("stage1-ewma-first", "stage1-ewma-first.yaml",
               "Stage 1 with P started at the first prediction (diagnostic)", "stage1", Quick(1, ORACLE),
               about="Why the Stage-1 ranking differs from the paper's: the same runs as Stage 1 with one change, "
                     "the EWMA starts at the first prediction instead of at zero."),
    Experiment("stage2", "stage2.yaml", "Stage 2: sync delay and messages", "stage2", Quick(1, ORACLE)),
    Experiment("size-radius", "size-radius.yaml", "Swarm size x radio radius (ESB, ESI; 9 runs per point)",
               "size_radius",
               Quick(1, dict(ORACLE, duration_s=100), {"network.radius_m": [0.3, 1.2], "protocol.stack": ["esi"],
                                                      "behavior.schedule.0.controller": ["A1"]}),
               group=("robots.count", "network.radius_m", "protocol.stack")),
    Experiment("switching", "switching.yaml", "Behavior switching C1 -> A1 -> D1", "switching",
               Quick(1, dict(ORACLE, duration_s=200))),
    Experiment("anomaly-halted", "anomaly-halted.yaml", "Anomaly scenario 1: one halted robot (3) in dispersal",
               "anomaly", Quick(1, ORACLE, {"protocol.stack": ["esb"]}), keep_runs=True),
    Experiment("anomaly-halted-oracle", "anomaly-halted-oracle.yaml",
               "Anomaly scenario 1 with the oracle classifier (diagnostic)", "anomaly",
               Quick(1, {}, {"protocol.stack": ["esb"]}), keep_runs=True,
               about="Why scenario 1 does not reproduce with the bundled TCN: the same runs with the oracle "
                     "classifier, which knows no behavior for the halted robot and so gives it uninformative "
                     "predictions, as a classifier that does not recognise its history would."),
    Experiment("anomaly-controller", "anomaly-controller.yaml",
               "Anomaly scenario 2: robots 0 and 5 on A1 among C1", "anomaly",
               Quick(1, {}, {"protocol.stack": ["esb"]}), keep_runs=True),
    Experiment("beyond-loss", "beyond-loss.yaml", "Beyond: Bernoulli loss 0-30% (dispersal)", "network",
               Quick(1, {}, {"network.loss.p": [0.0, 0.3]}), paper=False),
    Experiment("beyond-latency", "beyond-latency.yaml", "Beyond: mean latency 0-200 ms (dispersal)", "network",
               Quick(1, {}, {"network.latency": [{"model": "constant", "delay_s": 0.0},
                                                 {"model": "exponential", "min_s": 0.0, "mean_s": 0.2}]}),
               paper=False),
    Experiment("beyond-lossy", "beyond-lossy.yaml", "Beyond: 10% loss and 100 ms mean latency", "stage2",
               Quick(1, {}, {"behavior.schedule.0.controller": ["A1"]}), paper=False),
    Experiment("beyond-partition", "beyond-partition.yaml", "Beyond: partition, cut, crash, blackout", "stage2",
               Quick(1), paper=False),
    Experiment("beyond-100", "beyond-100.yaml", "Beyond: 100 robots (dispersal)", "stage2",
               Quick(1, {"duration_s": 150}, {"protocol.stack": ["esb"]}), paper=False),
    Experiment("beyond-1000", "beyond-1000.yaml", "Beyond: 1000 robots (dispersal)", "stage2",
               Quick(1, {"duration_s": 10}, {"protocol.stack": ["esb"]}), paper=False),
]}


def build_sweep(exp: Experiment, quick: bool = False) -> Sweep:
    """The experiment's sweep, validated and expanded; ``quick`` applies ``exp.quick``."""
    path = exp.path
    run_set = read_run_set(path, SweepFile)
    if quick:
        grid = dict(run_set.grid or {})
        grid.update(exp.quick.grid)
        fixed = dict(run_set.set)
        fixed.update(exp.quick.set)
        run_set = run_set.model_copy(update={"grid": grid or None, "set": fixed, "seeds": exp.quick.seeds})
    specs = expand(run_set, path.parent, source=str(path))
    return Sweep(name=exp.name, source=str(path), base=str(path.parent / run_set.scenario), specs=specs,
                 metrics=list(run_set.metrics), param_keys=run_set.varied_keys())


# ---- per-run measures -------------------------------------------------------------------------------

def _num(value: Any) -> float:
    return float("nan") if value is None else float(value)


@dataclass
class Run:
    """One finished run of an experiment: its store ``record``, resolved ``scenario`` and run ``dir``
    (None unless the experiment keeps run directories)."""

    record: dict[str, Any]
    scenario: dict[str, Any]
    dir: Path | None

    @property
    def summary(self) -> dict[str, Any]:
        return self.record["summary"]

    @property
    def params(self) -> dict[str, Any]:
        return self.record["params"]


def delta_s(run: Run) -> float:
    """Sync delay Delta of the run (s); NaN when no robot concluded."""
    return _num((run.summary.get("sync") or {}).get("delta_s"))


def delta_or_end_s(run: Run) -> float:
    """Delta (s), or the time from t_GT (from 0 without one) to the end of the run when no robot
    concluded: the worst a run can score, so that a swarm that never synchronized does not drop out of
    a mean."""
    d = delta_s(run)
    if math.isfinite(d):
        return d
    t_gt = run.summary.get("t_gt_s")
    return float(run.scenario["duration_s"]) - (float(t_gt) if t_gt is not None else 0.0)


def messages_until_convergence(run: Run) -> float:
    """Messages of every kind sent until the last robot concluded (until the end if not all did)."""
    counts = (run.summary.get("sync") or {}).get("messages_until_convergence") or {}
    return float(sum(counts.values())) if counts else float("nan")


def messages_sent(run: Run) -> float:
    """Messages sent in the whole run."""
    return float(run.summary["messages"]["sent"])


def concluded_fraction(run: Run) -> float:
    """Fraction of robots that concluded on the true behavior after t_GT."""
    sync = run.summary.get("sync") or {}
    n = sync.get("n_robots") or 0
    return float(sync.get("concluded", 0)) / n if n else float("nan")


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
    t_b = [t for t in (run.summary.get("sync") or {}).get("t_b") or [] if t is not None]
    return float(max(t_b) - min(t_b)) if len(t_b) > 1 else float("nan")


def groups_mean(run: Run) -> float:
    """Mean number of radio groups (connected components at the nominal radius) after t_GT."""
    return _num((run.summary.get("groups") or {}).get("mean"))


def switch_deltas(summary: dict[str, Any], n_steps: int) -> list[float]:
    """Delta (s) of each switch of an ``n_steps`` schedule: max - min of the robots' first switch times into
    step k = 1 .. n_steps - 1 (summary ``switches``).

    A robot that never switched enters at the end of the run (a lower bound, as for Delta); a switch no
    robot made is NaN."""
    n = summary["sync"]["n_robots"]
    end = float(summary["segments"][-1]["end_s"])
    out = []
    for step in range(1, n_steps):
        first: dict[int, float] = {}
        for s in summary["switches"]:
            if int(s["step"]) == step and s["robot"] not in first:
                first[s["robot"]] = float(s["time_s"])
        if not first:
            out.append(float("nan"))
            continue
        times = list(first.values()) + [end] * (n - len(first))
        out.append(max(times) - min(times))
    return out


def switched_fraction(summary: dict[str, Any], step: int) -> float:
    """Fraction of robots that switched into schedule step ``step``."""
    robots = {s["robot"] for s in summary["switches"] if int(s["step"]) == step}
    return len(robots) / summary["sync"]["n_robots"]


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


# ---- aggregation ------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Stat:
    """Mean and standard error (s.d. / sqrt(n), 0 for n = 1) of the finite values; n counts them."""

    mean: float
    se: float
    n: int

    def fmt(self, digits: int = 2) -> str:
        if self.n == 0:
            return "n/a"
        return f"{self.mean:.{digits}f} ± {self.se:.{digits}f}" if self.n > 1 else f"{self.mean:.{digits}f}"


def mean_se(values) -> Stat:
    """:class:`Stat` of the finite entries of ``values``."""
    x = np.asarray([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if len(x) == 0:
        return Stat(float("nan"), float("nan"), 0)
    se = float(x.std(ddof=1) / math.sqrt(len(x))) if len(x) > 1 else 0.0
    return Stat(float(x.mean()), se, len(x))


def group_key(run: Run, keys: list[str]) -> tuple:
    """The run's values of the varied ``keys`` (seeds pooled); mappings as sorted tuples."""
    out = []
    for k in keys:
        v = run.params.get(k)
        out.append(tuple(sorted(v.items())) if isinstance(v, dict) else v)
    return tuple(out)


def label(value: Any) -> str:
    """A short cell text for a parameter value (a latency mapping by its mean or delay, in ms)."""
    if isinstance(value, tuple):
        d = dict(value)
        if "stack" in d:
            return str(d["stack"])
        if "mean_s" in d or "delay_s" in d:
            return f"{1000 * d.get('mean_s', d.get('delay_s', 0.0)):g} ms"
        return ", ".join(f"{k}={v}" for k, v in value)
    return str(value)


def table(runs: list[Run], keys: list[str], measures: dict[str, Callable[[Run], float]]) -> dict[tuple, dict[str, Stat]]:
    """{group: {measure: Stat}} over runs grouped by ``keys``, groups in first-seen order."""
    groups: dict[tuple, list[Run]] = {}
    for run in runs:
        groups.setdefault(group_key(run, keys), []).append(run)
    return {g: {name: mean_se(fn(r) for r in rs) for name, fn in measures.items()} for g, rs in groups.items()}


def pooled(runs: list[Run], fn: Callable[[Run], float], **where: Any) -> Stat:
    """Stat of ``fn`` over the runs whose params match ``where`` (a key's dots written as ``__``)."""
    sel = [r for r in runs if all(r.params.get(k.replace("__", ".")) == v for k, v in where.items())]
    return mean_se(fn(r) for r in sel)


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


def _steps(run: Run) -> int:
    return len(run.scenario["behavior"]["schedule"])


#: Measures per figure kind: column name -> per-run function.
MEASURES: dict[str, dict[str, Callable[[Run], float]]] = {
    "stage1": {"|t_b - t_GT| (s)": formation_error_s, "early fraction": early_fraction},
    "stage2": {"t_GT (s)": lambda r: _num(r.summary.get("t_gt_s")), "Delta (s)": delta_s, "concluded": concluded_fraction,
               "msgs until conv.": messages_until_convergence, "msgs sent": messages_sent,
               "radio groups": groups_mean},
    "switching": {"Delta switch 1 (s)": lambda r: switch_deltas(r.summary, _steps(r))[0],
                  "Delta switch 2 (s)": lambda r: switch_deltas(r.summary, _steps(r))[1],
                  "switched 1": lambda r: switched_fraction(r.summary, 1),
                  "switched 2": lambda r: switched_fraction(r.summary, 2), "msgs sent": messages_sent},
    "anomaly": {"anomalous robots, last quarter": lambda r: anomaly_final(r, True),
                "highest normal robot, last quarter": lambda r: anomaly_final(r, False)},
}
MEASURES["size_radius"] = MEASURES["network"] = MEASURES["stage2"]


# ---- running ----------------------------------------------------------------------------------------

@dataclass
class Result:
    """An experiment after running: its sweep, store directory and finished runs (sweep order)."""

    experiment: Experiment
    sweep: Sweep
    store: Path
    runs: list[Run]
    failures: int = 0

    def table(self) -> dict[tuple, dict[str, Stat]]:
        return table(self.runs, self.sweep.param_keys, MEASURES[self.experiment.figure])


def plain(value: Any) -> Any:
    """``value`` with numpy scalars (anywhere in dicts and lists) as Python numbers."""
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return value.item() if isinstance(value, np.generic) else value


def _plain_call(job: tuple[Callable[[Any], Any], Any]) -> Any:
    fn, arg = job
    return plain(fn(arg))


class PlainResults:
    """An executor wrapper whose results pass through :func:`plain` in the worker.

    A run whose schedule switches on synchronized beliefs reports each switch's ``step`` as a numpy
    integer, which the results store's strict JSON cannot write; this keeps such runs storable."""

    def __init__(self, inner):
        self.inner = inner
        self.workers = inner.workers
        self.where = inner.where

    def submit(self, fn, arg):
        return self.inner.submit(_plain_call, (fn, arg))

    def wait_first(self, futures):
        return self.inner.wait_first(futures)


def run_experiment(exp: Experiment, out_dir: str | Path, executor, *, quick: bool = False, progress=None) -> Result:
    """Run ``exp`` (the runs not yet in ``out_dir/NAME``'s store) and load every finished run."""
    from .store import read_records
    from .sweep import run_sweep

    sweep = build_sweep(exp, quick)
    outcome = run_sweep(sweep, Path(out_dir) / exp.name, PlainResults(executor), keep_runs=exp.keep_runs, progress=progress)
    return load_result(exp, sweep, outcome.store, read_records(outcome.store / "results.jsonl"),
                       failures=len(outcome.failures))


def load_result(exp: Experiment, sweep: Sweep, store: Path, records: list[dict[str, Any]], failures: int = 0) -> Result:
    """The runs of ``sweep`` found in ``records``, in sweep order."""
    by_id = {r["id"]: r for r in records}
    runs = []
    for spec in sweep.specs:
        if spec.id in by_id:
            d = store / "runs" / spec.id
            runs.append(Run(by_id[spec.id], spec.scenario, d if d.is_dir() else None))
    return Result(exp, sweep, store, runs, failures)


# ---- claims -----------------------------------------------------------------------------------------

REPRODUCED, PARTLY, NOT, NOT_RUN = "reproduced", "partly", "not reproduced", "not run"


@dataclass(frozen=True)
class Verdict:
    """Our number for a claim, the verdict, and one line why."""

    ours: str
    verdict: str
    why: str


@dataclass(frozen=True)
class Claim:
    """A claim of REFERENCE.md "Paper results to reproduce": the experiments it needs and its rule."""

    key: str
    text: str
    paper: str  #: the paper's number, as it states it
    needs: tuple[str, ...]
    judge: Callable[[dict[str, Result]], Verdict]
    optional: tuple[str, ...] = ()  #: experiments the rule uses when they were run


STACK, CTRL = "protocol.stack", "behavior.schedule.0.controller"
BEHAVIORS = {"C1": "cyclic pursuit", "A1": "aggregation", "D1": "dispersal"}


def _f(x: float, digits: int = 2) -> str:
    return "n/a" if not math.isfinite(x) else f"{x:.{digits}f}"


def _sbc(_results: dict[str, Result]) -> Verdict:
    import json

    card = Path(__file__).resolve().parents[1] / "learn" / "weights" / "tcn-default.json"
    acc = float(json.loads(card.read_text())["test"]["accuracy"])
    ranking = architecture_ranking(PAPER_DIR.parents[1] / "docs" / "classifier.md")
    if ranking:
        best = ranking[0][0]
        ours = f"TCN test accuracy {acc:.3f}; best of six: {best} ({ranking[0][1]:.3f})"
        ok = acc > 0.95 and best == "tcn"
        if ok:
            return Verdict(ours, REPRODUCED, "from the bundled model card and docs/classifier.md's comparison table")
        top = ", ".join(f"{name} {a:.3f}" for name, a in ranking[:3])
        return Verdict(ours, PARTLY if acc > 0.95 else NOT,
                       f"> 95% holds; the top three ({top}) lie within {100 * (ranking[0][1] - ranking[2][1]):.1f} "
                       "points after the same short training from one seed on 216 correlated streams, so 'TCN best' "
                       "is not settled by our data (docs/classifier.md)")
    return Verdict(f"TCN test accuracy {acc:.3f}", PARTLY if acc > 0.95 else NOT,
                   "bundled TCN's held-out accuracy; the six-architecture comparison is not in docs/classifier.md "
                   "(run `syncsbc compare-models`), so 'TCN best' is unchecked")


def architecture_ranking(doc: Path) -> list[tuple[str, float]]:
    """(architecture, test accuracy) from a markdown table in ``doc`` with an architecture/model column
    naming the six and a column headed 'accuracy', best first; [] when there is none."""
    if not doc.is_file():
        return []
    names = {"tcn", "cnn", "gru", "lstm", "rnn", "transformer"}
    header: list[str] | None = None
    found: dict[str, float] = {}
    for line in doc.read_text(encoding="utf-8").splitlines():
        if not line.startswith("|"):
            header = None
            continue
        cells = [c.strip().strip("`*").lower() for c in line.strip().strip("|").split("|")]
        if header is None:
            header = cells
            continue
        acc_col = next((i for i, h in enumerate(header) if "accuracy" in h), None)
        if acc_col is None or not cells or cells[0] not in names or acc_col >= len(cells):
            continue
        try:
            found[cells[0]] = float(cells[acc_col].split()[0])
        except ValueError:
            continue
    if len(found) < 6:
        return []
    return sorted(found.items(), key=lambda kv: -kv[1])


def stack_of(run: Run) -> str:
    """The run's protocol stack: its varied parameter, else its scenario's."""
    if STACK in run.params:
        return str(run.params[STACK])
    return str((run.scenario.get("protocol") or {}).get("stack", ""))


def stage1_ranking(runs: list[Run]) -> list[tuple[str, Stat]]:
    """Stage-1 strategies by pooled mean |t_b - t_GT| (behaviors and seeds pooled), lowest first."""
    stacks = list(dict.fromkeys(stack_of(r) for r in runs))
    ranked = [(st, mean_se(formation_error_s(r) for r in runs if stack_of(r) == st)) for st in stacks]
    return sorted(ranked, key=lambda kv: kv[1].mean if math.isfinite(kv[1].mean) else math.inf)


def first_prediction_s(scenario: dict[str, Any]) -> float:
    """When a robot's first classifier window is full, s after its boot: window samples / sensor rate.
    (The default window, 600 samples, is also the bundled checkpoint's.)"""
    from ..scenario.classifier import DEFAULT_WINDOW

    if "classifier" not in scenario or "sensor" not in scenario:
        return float("nan")
    window = scenario["classifier"].get("window") or DEFAULT_WINDOW
    return float(window) / float(scenario["sensor"]["rate_hz"])


def _late_fraction(runs: list[Run]) -> float:
    """Fraction of runs whose t_GT comes before the first classifier prediction."""
    with_gt = [r for r in runs if r.summary.get("t_gt_s") is not None and math.isfinite(first_prediction_s(r.scenario))]
    if not with_gt:
        return float("nan")
    return sum(float(r.summary["t_gt_s"]) < first_prediction_s(r.scenario) for r in with_gt) / len(with_gt)


def _stage1(results: dict[str, Result]) -> Verdict:
    runs = results["stage1"].runs
    ranking = stage1_ranking(runs)
    ours = "defaults: " + ", ".join(f"{s} {st.mean:.1f} s" for s, st in ranking)
    tuned = results.get("stage1-tuned")
    if tuned is not None and tuned.runs:  # the paper tuned each strategy; judge the tuned ones when run
        ranking = stage1_ranking(tuned.runs)
        ours += "; tuned: " + ", ".join(f"{s} {st.mean:.1f} s" for s, st in ranking)
    first = results.get("stage1-ewma-first")
    first_rank = stage1_ranking(first.runs) if first is not None and first.runs else []
    if first_rank:
        ours += "; P from the first prediction: " + ", ".join(f"{s} {st.mean:.1f} s" for s, st in first_rank)
    which = "tuned" if tuned is not None and tuned.runs else "default"
    order = [s for s, _ in ranking]
    if order[:2] == ["sample_hold", "averaging"]:
        return Verdict(ours, REPRODUCED, f"mean |t_b - t_GT| ({which} parameters) ranks S&H first, averaging second")
    why = f"{order[0]} has the lowest mean |t_b - t_GT| with {which} parameters, not S&H"
    first_s, late = first_prediction_s(runs[0].scenario), _late_fraction(runs)
    if math.isfinite(first_s) and math.isfinite(late):
        why += (f". The first prediction comes {first_s:.1f} s after boot (a full classifier window at the sensor "
                f"rate), after t_GT in {100 * late:.0f}% of the runs: there no strategy can believe early, and the one "
                "that follows P fastest wins: P starts at zero with alpha ramping from 0.05, which thresholds on P's "
                "magnitude (S&H, averaging) wait out and entropy fusion, normalising P, does not")
    if first_rank:
        why += ("; with P started at the first prediction (diagnostic below) the order becomes "
                + ", ".join(f"{s} {st.mean:.1f} s" for s, st in first_rank))
        ties = []
        for ctrl, behavior in BEHAVIORS.items():
            means = [mean_se(formation_error_s(r) for r in first.runs
                             if stack_of(r) == st and r.params.get(CTRL) == ctrl).mean for st, _ in first_rank]
            if all(math.isfinite(m) for m in means) and max(means) - min(means) < 0.5:
                ties.append(f"{behavior} ({np.mean(means):.1f} s)")
        if ties:
            why += (", and on " + " and ".join(ties) + " all strategies form their beliefs together: the gaps of the "
                    "default runs there are the EWMA's warm-up alone")
    if order[0] == "sample_hold":
        return Verdict(ours, PARTLY, f"S&H lowest ({which} parameters), but {order[1]} second")
    return Verdict(ours, NOT, why)


def _per_behavior(runs: list[Run], stack: str, fn=None) -> dict[str, Stat]:
    fn = fn or delta_s
    return {c: pooled(runs, fn, protocol__stack=stack, behavior__schedule__0__controller=c)
            for c in BEHAVIORS if any(r.params.get(CTRL) == c for r in runs)}


def _stage2_bound(results: dict[str, Result]) -> Verdict:
    runs = results["stage2"].runs
    parts, worst, means = [], 0.0, []
    for stack in ("esb", "esi"):
        per = _per_behavior(runs, stack)
        vals = [st.mean for st in per.values()]
        worst = max([worst] + vals)
        means.append(pooled(runs, delta_s, protocol__stack=stack).mean)
        parts.append(f"{stack.upper()} " + "/".join(_f(v) for v in vals) + " s")
    ours = "; ".join(parts) + f" (C1/A1/D1); averages {_f(means[0])} and {_f(means[1])} s"
    if worst < 5 and max(means) < 1:
        return Verdict(ours, REPRODUCED, "every behavior under 5 s, both averages under 1 s")
    if worst < 5:
        return Verdict(ours, PARTLY, "every behavior under 5 s, but an average is above 1 s")
    return Verdict(ours, NOT if max(means) >= 5 else PARTLY,
                   "a behavior's mean Delta is 5 s or more (look at the dispersal runs: the swarm splits out of range)")


def _stage2_pure(results: dict[str, Result]) -> Verdict:
    runs = results["stage2"].runs
    pure = pooled(runs, delta_s, protocol__stack="pure_sh")
    others = max(pooled(runs, delta_s, protocol__stack=s).mean for s in ("esb", "esi"))
    ours = f"PureSH mean Delta {_f(pure.mean)} s (ESB/ESI worst {_f(others)} s)"
    if pure.mean > 10:
        return Verdict(ours, REPRODUCED, "PureSH (agreement on local beliefs only) spreads its conclusions over 10 s or more")
    if pure.mean > 2 * others:
        pure_runs = [r for r in runs if stack_of(r) == "pure_sh"]
        spread = mean_se(belief_spread_s(r) for r in pure_runs)
        boot = float(pure_runs[0].scenario["control"]["boot_jitter_s"]) if pure_runs else float("nan")
        return Verdict(ours, PARTLY,
                       "PureSH is clearly the worst, but under the paper's 10 s. Its Delta is the spread of the robots' "
                       f"own belief times, and those form {spread.mean:.1f} s apart on average: every robot's first "
                       f"prediction comes one window after boot (boots spread over {boot:g} s) and the bundled TCN is "
                       "confident and agrees across robots, so local beliefs rise almost together")
    return Verdict(ours, NOT, "PureSH is not clearly worse than ESB/ESI")


def _stage2_messages(results: dict[str, Result]) -> Verdict:
    runs = results["stage2"].runs
    msgs = {s: pooled(runs, messages_until_convergence, protocol__stack=s).mean for s in ("pure_sh", "esb", "esi")}
    delta = {s: pooled(runs, delta_s, protocol__stack=s).mean for s in ("esb", "esi")}
    ours = (f"msgs until conv. PureSH {msgs['pure_sh']:.0f}, ESB {msgs['esb']:.0f}, ESI {msgs['esi']:.0f}; "
            f"Delta ESB {_f(delta['esb'])} s, ESI {_f(delta['esi'])} s")
    fewest = msgs["esi"] < min(msgs["esb"], msgs["pure_sh"])
    tightest = delta["esb"] < delta["esi"]
    if fewest and tightest:
        return Verdict(ours, REPRODUCED, "ESI sends the fewest messages; ESB synchronizes tighter at a higher cost")
    if fewest or tightest:
        return Verdict(ours, PARTLY, "ESI fewest messages" if fewest else "ESB tightest, but ESI not the cheapest")
    return Verdict(ours, NOT, "neither ordering holds")


@dataclass(frozen=True)
class SplitEvidence:
    """ESI runs of the size-radius sweep that split into radio groups after t_GT, against those that did not."""

    split: Stat  #: Delta (s; never concluded: to the end) of the split runs
    whole: Stat  #: the same for runs in one group
    behaviors: tuple[str, ...]  #: the behaviors of the split runs
    groups: float  #: their mean group count

    @property
    def hurts(self) -> bool:
        """Splitting at least doubles ESI's Delta."""
        return self.split.n > 0 and self.whole.n > 0 and self.split.mean > 2 * self.whole.mean

    def text(self) -> str:
        if not self.split.n:
            return "; no size-radius run split either (down to the smallest radius)"
        return (f"; where a size-radius run splits ({self.split.n} ESI runs: {', '.join(self.behaviors)}; mean "
                f"{self.groups:.1f} groups) ESI's Delta is {_f(self.split.mean)} s against {_f(self.whole.mean)} s "
                "in one group")


def split_evidence(results: dict[str, Result]) -> SplitEvidence | None:
    """:class:`SplitEvidence` from the size-radius runs (None when that experiment was not run)."""
    sr = results.get("size-radius")
    if sr is None or not sr.runs:
        return None
    esi = [r for r in sr.runs if stack_of(r) == "esi" and math.isfinite(groups_mean(r))]
    split = [r for r in esi if groups_mean(r) > 1.05]
    whole = [r for r in esi if groups_mean(r) <= 1.05]
    return SplitEvidence(mean_se(delta_or_end_s(r) for r in split), mean_se(delta_or_end_s(r) for r in whole),
                         tuple(sorted({BEHAVIORS.get(r.params.get(CTRL), "?") for r in split})),
                         mean_se(groups_mean(r) for r in split).mean if split else float("nan"))


def _stage2_split(results: dict[str, Result]) -> Verdict:
    runs = results["stage2"].runs
    per = _per_behavior(runs, "esi")
    worst = max(per, key=lambda c: per[c].mean if math.isfinite(per[c].mean) else -1)
    groups = _per_behavior(runs, "esi", groups_mean)
    ours = "ESI mean Delta " + ", ".join(f"{BEHAVIORS[c]} {_f(st.mean)} s" for c, st in per.items())
    if any(st.n for st in groups.values()):
        ours += "; radio groups after t_GT " + ", ".join(f"{BEHAVIORS[c]} {_f(st.mean)}" for c, st in groups.items())
    ev = split_evidence(results)
    evidence = ev.text() if ev is not None else ""
    if per[worst].mean < 1:
        agg = groups.get("A1")
        whole = agg is not None and agg.n and agg.mean <= 1.05
        why = ("no behavior hurts ESI here (all under 1 s)"
               + (": the aggregated swarm stays one radio group (A1 makes a single pile well inside the radius)"
                  if whole else "") + evidence)
        if ev is not None and ev.hurts and "aggregation" not in ev.behaviors:
            return Verdict(ours, PARTLY, why + ": splitting does hurt ESI, but the swarms that split are not "
                                               "aggregating ones")
        if ev is not None and ev.hurts:
            return Verdict(ours, PARTLY, why + ": splits, aggregation among them, hurt ESI at other sizes and radii")
        return Verdict(ours, NOT, why)
    if worst == "A1":
        return Verdict(ours, REPRODUCED, "aggregation is ESI's worst behavior" + evidence)
    return Verdict(ours, PARTLY, f"ESI's worst is {BEHAVIORS[worst]}, not aggregation" + evidence)


def _size_radius(results: dict[str, Result]) -> Verdict:
    runs = results["size-radius"].runs
    radii = sorted({r.params["network.radius_m"] for r in runs})
    sizes = sorted({r.params["robots.count"] for r in runs})
    by_r = {x: pooled(runs, delta_or_end_s, network__radius_m=x).mean for x in radii}
    by_n = {x: pooled(runs, delta_or_end_s, robots__count=x).mean for x in sizes}
    done = {x: pooled(runs, concluded_fraction, robots__count=x).mean for x in sizes}
    ours = ("Delta (no robot concluded: t_end - t_GT) by radius " + ", ".join(f"{x} m {_f(v)} s" for x, v in by_r.items()) +
            "; by size " + ", ".join(f"{x} {_f(v)} s ({100 * done[x]:.0f}% concluded)" for x, v in by_n.items()))
    stacks = sorted({stack_of(r) for r in runs})
    wide = [r for r in runs if r.params["network.radius_m"] == radii[-1]]
    ours += f"; at {radii[-1]} m by size (" + "/".join(str(n) for n in sizes) + "): " + ", ".join(
        f"{st} " + "/".join(_f(pooled([r for r in wide if stack_of(r) == st], delta_or_end_s, robots__count=n).mean)
                            for n in sizes) + " s" for st in stacks)
    radius_helps = by_r[radii[-1]] < by_r[radii[0]]
    size_helps = by_n[sizes[-1]] < by_n[sizes[0]]
    narrow = [r for r in runs if r.params["network.radius_m"] == radii[0]]
    groups = {n: pooled(narrow, groups_mean, robots__count=n).mean for n in sizes}
    why_size = ""
    if all(math.isfinite(g) for g in groups.values()):
        why_size = (f"; at {radii[0]} m the swarm falls into more radio groups the more robots it has (mean "
                    + "/".join(f"{g:.1f}" for g in groups.values()) + " groups after t_GT), and with "
                    f"{sizes[-1]} robots {100 * (1 - done[sizes[-1]]):.0f}% of the robots never conclude (the SBC "
                    "was trained on 8)")
    if radius_helps and size_helps:
        return Verdict(ours, REPRODUCED, "the largest radius and the largest swarm have the smallest mean Delta")
    if radius_helps:
        return Verdict(ours, PARTLY, "a larger radius helps; a larger swarm does not" + why_size)
    if size_helps:
        return Verdict(ours, PARTLY, "a larger swarm helps, a larger radius does not")
    return Verdict(ours, NOT, "neither a larger radius nor a larger swarm lowered Delta" + why_size)


def _switching(results: dict[str, Result]) -> Verdict:
    runs = results["switching"].runs
    m = MEASURES["switching"]
    vals = {s: [pooled(runs, m[f"Delta switch {k} (s)"], protocol__stack=s).mean for k in (1, 2)]
            for s in ("pure_sh", "esb", "esi")}
    made = {s: [pooled(runs, m[f"switched {k}"], protocol__stack=s).mean for k in (1, 2)] for s in vals}
    ours = "; ".join(f"{s} {_f(a)} s and {_f(b)} s" for s, (a, b) in vals.items())
    short = [f"{s} {100 * a:.0f}%/{100 * b:.0f}%" for s, (a, b) in made.items() if min(a, b) < 1]
    if short:
        ours += " (robots that made switch 1/2: " + ", ".join(short) + "; the rest count at the end: lower bounds)"
    pure, esb, esi = vals["pure_sh"], vals["esb"], vals["esi"]
    finite = all(math.isfinite(x) for v in vals.values() for x in v)
    if not finite:
        return Verdict(ours, NOT, "a switch was never made in some run (see the switched columns)")
    ordered = all(p > max(b, i) for p, b, i in zip(pure, esb, esi))
    if max(esb) < 1 and max(esi) < 5 and min(pure) > 5 and ordered and not short:
        return Verdict(ours, REPRODUCED, "PureSH switches seconds apart; ESB within 1 s, ESI within 5 s, on both switches")
    if ordered and max(esb) < 1 and max(esi) < 5 and short:
        return Verdict(ours, PARTLY, "ESB and ESI as the paper; PureSH's unsynchronized switches split the swarm across "
                                     "controllers, so some robots never made a switch and its Delta is far above 18/26 s")
    if ordered:
        return Verdict(ours, PARTLY, "the ordering holds (PureSH loosest), the magnitudes differ: PureSH switches on "
                                     "each robot's own belief, and with the bundled TCN those form close together "
                                     "(see the agreement-only claim)")
    return Verdict(ours, NOT, "PureSH is not the loosest on every switch")


def anomalous_belief(run: Run) -> float:
    """Mean over the anomalous robots, last quarter of the run, of their own smoothed prediction P for the
    swarm's behavior (the first schedule step's). NaN without a run directory."""
    if run.dir is None or not (run.dir / "beliefs.csv").is_file():
        return float("nan")
    behavior = run.summary.get("behavior")
    bad = set(anomalous_robots(run.scenario))
    late = 0.75 * float(run.scenario["duration_s"])
    vals = []
    with open(run.dir / "beliefs.csv", newline="") as fh:
        for row in csv.DictReader(fh):
            if int(row["robot"]) in bad and float(row["time_s"]) >= late and f"P_{behavior}" in row:
                vals.append(float(row[f"P_{behavior}"]))
    return float(np.mean(vals)) if vals else float("nan")


def _anomaly(name: str, diagnostic: str | None = None) -> Callable[[dict[str, Result]], Verdict]:
    def judge(results: dict[str, Result]) -> Verdict:
        runs = results[name].runs
        bad = mean_se(anomaly_final(r, True) for r in runs)
        good = mean_se(anomaly_final(r, False) for r in runs)
        ours = f"last-quarter anomaly likelihood: anomalous robots {_f(bad.mean)}, highest normal robot {_f(good.mean)}"
        if not math.isfinite(bad.mean):
            return Verdict(ours, NOT, "no beliefs.csv to read")
        if bad.mean > 0.5 and bad.mean > good.mean + 0.2:
            return Verdict(ours, REPRODUCED, "the anomalous robots' likelihood rises and stays above every normal robot's")
        if bad.mean > good.mean:
            return Verdict(ours, PARTLY, "the anomalous robots end higher than the normal ones, but not clearly")
        own = mean_se(anomalous_belief(r) for r in runs)
        why = ("the anomalous robots' own evidence agrees with the swarm's, so no disagreement is counted: their own "
               f"classifier gives the swarm's behavior P = {_f(own.mean)} in the last quarter")
        diag = results.get(diagnostic) if diagnostic else None
        if diag is not None and diag.runs:
            d_bad = mean_se(anomaly_final(r, True) for r in diag.runs)
            d_good = mean_se(anomaly_final(r, False) for r in diag.runs)
            why += (f". With a classifier that does not recognise the anomalous robot (the oracle, diagnostic below) "
                    f"its likelihood ends at {_f(d_bad.mean)} against {_f(d_good.mean)} for the highest normal robot: "
                    "the protocols flag it, the bundled TCN does not give them the disagreement to flag")
        return Verdict(ours, NOT, why)
    return judge


CLAIMS: list[Claim] = [
    Claim("sbc", "SBC > 95% accuracy on held-out test data; TCN best of the six architectures", "> 95%, TCN best", (), _sbc),
    Claim("stage1", "Stage 1: Sample-and-Hold has the lowest belief-formation delay against t_GT; Averaging next",
          "S&H < Averaging < others", ("stage1",), _stage1, ("stage1-tuned", "stage1-ewma-first")),
    Claim("stage2-bound", "Stage 2: ESB and ESI < 5 s sync delay on every behavior; < 1 s average in simulation",
          "< 5 s each, < 1 s average", ("stage2",), _stage2_bound),
    Claim("stage2-pure", "Agreement-only methods > 10 s sync delay", "> 10 s", ("stage2",), _stage2_pure),
    Claim("stage2-messages", "ESI needs the fewest messages; ESB synchronizes tightest at a higher message cost",
          "ESI fewest msgs, ESB lowest Delta", ("stage2",), _stage2_messages),
    Claim("stage2-split", "Aggregation can split into groups out of range of each other, which hurts ESI",
          "qualitative", ("stage2",), _stage2_split, ("size-radius",)),
    Claim("size-radius", "Larger radius and larger swarm (5, 8, 16 robots; SBC trained on 8) improve synchronization",
          "qualitative", ("size-radius",), _size_radius),
    Claim("switching", "Behavior switching C1 -> A1 -> D1, sync delay per switch",
          "PureSH 18.0, 26.0 s; ESB 0.093, 0.093 s; ESI 1.99, 0.0 s", ("switching",), _switching),
    Claim("anomaly-halted", "Anomaly scenario 1: a halted robot among dispersing ones sees its anomaly likelihood rise",
          "rises over time", ("anomaly-halted",), _anomaly("anomaly-halted", "anomaly-halted-oracle"),
          ("anomaly-halted-oracle",)),
    Claim("anomaly-controller", "Anomaly scenario 2: two robots on a different controller see their anomaly likelihood rise",
          "rises over time", ("anomaly-controller",), _anomaly("anomaly-controller")),
]


def judge_all(results: dict[str, Result]) -> list[tuple[Claim, Verdict]]:
    """Every claim with its verdict; a claim whose experiments were not run (or have no runs) is 'not run'."""
    out = []
    for claim in CLAIMS:
        missing = [n for n in claim.needs if n not in results or not results[n].runs]
        if missing:
            out.append((claim, Verdict("-", NOT_RUN, f"experiment {', '.join(missing)} not run")))
            continue
        try:
            out.append((claim, claim.judge(results)))
        except (KeyError, IndexError, ValueError, ZeroDivisionError) as exc:
            out.append((claim, Verdict("-", NOT, f"cannot score the runs: {type(exc).__name__}: {exc}")))
    return out
