"""The paper's experiments by name (data): which sweep file, how ``--quick`` shrinks it, which figure.

Each :class:`Experiment` names a sweep file in the shipped ``scenarios/paper/`` (the data package
``syncsbc.scenarios``, found through importlib.resources, so it works from a wheel as from a checkout)
and the figure kind whose measures score it (:mod:`.measures`). :func:`build_sweep` expands it, quick
or full, through the sweep engine.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from .sweep import Sweep, SweepFile, expand, read_run_set


def paper_dir() -> Path:
    """The directory of the paper's sweep files: ``scenarios/paper`` of the installed package data."""
    root = resources.files("syncsbc.scenarios")
    return Path(str(root.joinpath("paper")))


@dataclass(frozen=True)
class Quick:
    """How ``--quick`` shrinks an experiment: ``seeds``, extra fixed overrides, replaced grid axes."""

    seeds: int | list[int] = 1
    set: dict[str, Any] = field(default_factory=dict)
    grid: dict[str, list[Any]] = field(default_factory=dict)
    zip: dict[str, list[Any]] | None = None  #: replaces the file's zip groups when given


@dataclass(frozen=True)
class Experiment:
    """A named paper (or beyond-the-paper) experiment."""

    name: str
    file: str  #: sweep file name in paper_dir()
    title: str
    figure: str  #: which figure report.py draws: stage1, stage2, size_radius, switching, anomaly, network
    quick: Quick = field(default_factory=Quick)
    keep_runs: bool = False  #: the measures need the run directories (beliefs.csv)
    paper: bool = True  #: False for our own experiments beyond the paper
    group: tuple[str, ...] = ()  #: the varied keys the report's table groups by (default: all; others pooled)
    about: str = ""  #: a sentence under the title: what the experiment is for (a diagnostic names the claim)

    @property
    def path(self) -> Path:
        return paper_dir() / self.file


ORACLE = {"classifier.model": "oracle"}
A1 = {"behavior.schedule.0.controller": ["A1"]}  #: quick Stage-1 runs: aggregation only (both rule sets)

EXPERIMENTS: dict[str, Experiment] = {e.name: e for e in [
    Experiment("stage1", "stage1.yaml", "Stage 1: belief-formation delay against t_GT", "stage1",
               Quick(1, ORACLE, A1)),
    Experiment("stage1-tuned", "stage1-tuned.yaml", "Stage 1 with parameters tuned by syncsbc tune", "stage1",
               Quick(1, ORACLE, A1)),
    Experiment("stage1-ewma-first", "stage1-ewma-first.yaml",
               "Stage 1 with P started at the first prediction (diagnostic)", "stage1", Quick(1, ORACLE, A1),
               about="Why the Stage-1 ranking differs from the paper's: the same runs as Stage 1 with one change, "
                     "the EWMA starts at the first prediction instead of at zero."),
    Experiment("stage2", "stage2.yaml", "Stage 2: sync delay and messages", "stage2",
               Quick(1, dict(ORACLE, duration_s=90), {"behavior.schedule.0.controller": ["A1", "D1"]})),
    Experiment("size-radius", "size-radius.yaml", "Swarm size x radio radius (ESB, ESI; 9 runs per point)",
               "size_radius",
               Quick(1, dict(ORACLE, duration_s=100), {"network.radius_m": [0.3, 1.2], "protocol.stack": ["esi"],
                                                      "behavior.schedule.0.controller": ["A1"]},
                     {"robots.count": [5, 16], "metrics.bands": ["builtin:robots-5", "builtin:robots-16"]}),
               group=("robots.count", "network.radius_m", "protocol.stack", "protocol.rules")),
    Experiment("switching", "switching.yaml", "Behavior switching C1 -> A1 -> D1", "switching",
               Quick(1, dict(ORACLE, duration_s=200))),
    Experiment("anomaly-halted", "anomaly-halted.yaml", "Anomaly scenario 1: one halted robot (3) in dispersal",
               "anomaly", Quick(1, ORACLE, {"protocol.stack": ["esb"]}), keep_runs=True),
    Experiment("anomaly-halted-oracle", "anomaly-halted-oracle.yaml",
               "Anomaly scenario 1 with the oracle classifier (diagnostic)", "anomaly",
               Quick(1, {}, {"protocol.stack": ["esb"]}), keep_runs=True,
               about="How scenario 1 depends on the classifier: the same runs with the oracle classifier, which "
                     "knows no behavior for the halted robot and so gives it uninformative predictions, as a "
                     "classifier that does not recognise its history would (the bundled TCN before its retraining "
                     "on randomised conditions read the halted robot's stream as dispersal, and scenario 1 did "
                     "not reproduce with it)."),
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
               Quick(1, {"duration_s": 75}, {"protocol.stack": ["esb"]}), paper=False),
    Experiment("beyond-1000", "beyond-1000.yaml", "Beyond: 1000 robots (dispersal)", "stage2",
               Quick(1, {"duration_s": 5}, {"protocol.stack": ["esb"]}), paper=False),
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
        update = {"grid": grid or None, "set": fixed, "seeds": exp.quick.seeds}
        if exp.quick.zip is not None:
            update["zip"] = exp.quick.zip
        run_set = run_set.model_copy(update=update)
    specs = expand(run_set, path.parent, source=str(path))
    return Sweep(name=exp.name, source=str(path), base=str(path.parent / run_set.scenario), specs=specs,
                 metrics=list(run_set.metrics), param_keys=run_set.varied_keys())
