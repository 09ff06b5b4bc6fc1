"""``syncsbc tune FILE``: tune each Stage-1 strategy's belief parameters with Optuna (docs/sweeps.md)."""

from __future__ import annotations

import sys
from pathlib import Path

import typer
from rich.console import Console
from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                           TimeRemainingColumn)
from rich.table import Table


def register(app: typer.Typer) -> None:
    @app.command("tune")
    def tune(
        file: Path = typer.Argument(..., help="Tune file: a sweep's scenario, set, grid, zip, seeds, plus strategies, trials, space."),
        out: Path = typer.Option(None, "--out", "-o", help="Tune directory (default: runs/tune/NAME)."),
        trials: int = typer.Option(None, "--trials", "-n", min=1, help="Finished trials per strategy (default: the file's)."),
        strategy: list[str] = typer.Option([], "--strategy", "-s", help="Tune only this strategy (repeatable; default: the file's)."),
        workers: int = typer.Option(1, "--workers", "-w", help="Runs at once: local processes, or LocalCluster workers with --dask local."),
        dask: str = typer.Option(None, "--dask", help="Run on Dask: a scheduler address tcp://HOST:PORT, or 'local'."),
        storage: str = typer.Option(None, "--storage", help="Optuna RDB URL (e.g. postgresql://USER@HOST/DB) shared by hosts; default: the journal file OUT/study.journal."),
        set_: list[str] = typer.Option([], "--set", help="Extra fixed override key.path=value for every run (repeatable)."),
        quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar or table."),
    ) -> None:
        """Minimise the delay from t_GT to internal belief formation (early beliefs penalised); write best-STRATEGY.yaml."""
        from ..errors import require_extra

        require_extra("optuna", "tune", "syncsbc tune")
        from ..experiments.executors import make_executor
        from ..experiments.tune import load_tune, open_storage, run_tune

        console = Console(stderr=True)
        plan = load_tune(file, extra_overrides=set_, strategies=strategy or None)
        out_dir = out if out is not None else Path("runs") / "tune" / plan.name
        rdb = open_storage(storage, out_dir) if storage else None  # a bad URL fails here, nothing written
        budget = trials or plan.file.trials
        with make_executor(workers, dask) as executor:  # so does an unreachable scheduler
            runs = len(next(iter(plan.specs.values())))
            if not quiet:
                console.print(f"tune [bold]{plan.name}[/]: {', '.join(plan.specs)}, {budget} trials x {runs} runs each, "
                              f"on {executor.where}", highlight=False)
            with Progress(TextColumn("[bold]{task.description:<12}"), BarColumn(), MofNCompleteColumn(),
                          TextColumn("{task.fields[best]}"), TimeElapsedColumn(), TextColumn("eta"), TimeRemainingColumn(),
                          console=console, disable=quiet) as bar:

                def progress(name: str):
                    task = bar.add_task(name, total=budget, best="")

                    def update(done: int, total: int, best: float | None) -> None:
                        bar.update(task, completed=min(done, total), total=total,
                                   best="" if best is None else f"best {best:.3f} s")

                    return update

                results = run_tune(plan, out_dir, executor, storage=rdb, trials=budget, progress=progress)
        if not quiet:
            table = Table(title=f"tune {plan.name} -> {out_dir}")
            for column in ("strategy", "trials", "objective (s)", "late mean (s)", "early", "missed", "best parameters", "override file"):
                table.add_column(column, no_wrap=column != "best parameters", overflow="fold")
            for r in results:
                a = r.attrs
                params = "\n".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}" for k, v in sorted(r.best_params.items()))
                table.add_row(r.strategy, str(r.finished), "-" if r.best_value is None else f"{r.best_value:.3f}",
                              "-" if a.get("late_mean_s") is None else f"{a['late_mean_s']:.2f}",
                              f"{a.get('early_fraction', 0):.0%}", f"{a.get('missed_fraction', 0):.0%}", params or "-",
                              Path(r.override_file).name if r.override_file else "-")
            # Piped output is not a terminal: rich would squeeze the table into 80 columns and cut cells short.
            out_console = Console() if sys.stdout.isatty() else Console(width=max(100, Console(width=10_000).measure(table).maximum))
            out_console.print(table)
        if any(r.best_value is None for r in results):
            console.print("[bold red]some strategies have no completed trial[/] (see tune.json)", highlight=False)
            raise typer.Exit(1)
