"""Running an experiment into its results store, and reading its finished runs back."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .measures import MEASURES, Run, functions
from .registry import Experiment, build_sweep
from .stats import Stat, table
from .sweep import Sweep


@dataclass
class Result:
    """An experiment after running: its sweep, store directory and finished runs (sweep order)."""

    experiment: Experiment
    sweep: Sweep
    store: Path
    runs: list[Run]
    failures: int = 0

    def table(self) -> dict[tuple, dict[str, Stat]]:
        return table(self.runs, self.sweep.param_keys, functions(MEASURES[self.experiment.figure]))


def run_experiment(exp: Experiment, out_dir: str | Path, executor, *, quick: bool = False, progress=None) -> Result:
    """Run ``exp`` (the runs not yet in ``out_dir/NAME``'s store) and load every finished run."""
    from .store import read_records
    from .sweep import run_sweep

    sweep = build_sweep(exp, quick)
    outcome = run_sweep(sweep, Path(out_dir) / exp.name, executor, keep_runs=exp.keep_runs, progress=progress)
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
