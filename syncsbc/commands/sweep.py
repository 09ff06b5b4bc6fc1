"""``syncsbc sweep FILE``: run a sweep file's runs in parallel into a results store (docs/sweeps.md)."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console
from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                           TimeRemainingColumn)


def default_store(name: str) -> Path:
    return Path("runs") / "sweeps" / name


def register(app: typer.Typer) -> None:
    @app.command("sweep")
    def sweep(
        file: Path = typer.Argument(..., help="Sweep file: scenario, set, grid, zip, seeds, metrics."),
        out: Path = typer.Option(None, "--out", "-o", help="Results store directory (default: runs/sweeps/NAME)."),
        workers: int = typer.Option(1, "--workers", "-w", help="Runs at once: local processes, or LocalCluster workers with --dask local."),
        dask: str = typer.Option(None, "--dask", help="Run on Dask: a scheduler address tcp://HOST:PORT, or 'local' to start a LocalCluster."),
        set_: list[str] = typer.Option([], "--set", help="Extra fixed override key.path=value for every run (repeatable)."),
        keep_runs: bool = typer.Option(False, "--keep-runs", help="Also write each run directory to OUT/runs/ID."),
        dry_run: bool = typer.Option(False, "--dry-run", help="Validate and count the runs; run nothing, write nothing."),
        lockstep: int = typer.Option(0, "--lockstep", help="Step runs that differ only in seed K at a time in one process, together (0: off; docs/sweeps.md)."),
        quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
    ) -> None:
        """Run every (grid point, seed) of FILE not yet in the store; a rerun skips finished runs."""
        from ..errors import UserError
        from ..experiments.executors import make_executor
        from ..experiments.store import ResultsStore, read_records
        from ..experiments.sweep import load_sweep, run_sweep

        console = Console(stderr=True)
        if lockstep < 0:
            raise UserError("must be 0 (off) or a group size of at least 1", source="--lockstep")
        plan = load_sweep(file, extra_overrides=set_)  # every run's scenario validated here
        store_dir = out if out is not None else default_store(plan.name)
        finished = {r["id"] for r in read_records(store_dir / "results.jsonl")} if store_dir.is_dir() else set()
        pending = sum(1 for s in plan.specs if s.id not in finished)
        if dry_run:
            typer.echo(f"{plan.name}: {len(plan.specs)} runs, {len(plan.specs) - pending} finished, {pending} to run -> {store_dir}")
            return
        with make_executor(workers, dask) as executor:  # an unreachable scheduler fails here, store untouched
            if not quiet:
                console.print(f"sweep [bold]{plan.name}[/]: {pending} of {len(plan.specs)} runs on {executor.where}", highlight=False)
            with Progress(
                TextColumn(f"[bold]{plan.name}[/]"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[failed]}"),
                TimeElapsedColumn(), TextColumn("eta"), TimeRemainingColumn(), console=console, disable=quiet,
            ) as bar:
                task = bar.add_task("runs", total=pending, failed="")

                def progress(done: int, total: int, failed: int) -> None:
                    bar.update(task, completed=done, total=total, failed=f"[red]{failed} failed[/]" if failed else "")

                outcome = run_sweep(plan, store_dir, executor, keep_runs=keep_runs, progress=progress,
                                    lockstep=lockstep)
        store = ResultsStore(outcome.store, plan.metrics)
        if not quiet:
            console.print(
                f"ran {outcome.ran - len(outcome.failures)}, {outcome.skipped} already finished"
                f"{f', {len(outcome.failures)} failed' if outcome.failures else ''} -> "
                f"{store.results_path}, {outcome.store / 'summary.csv'}", highlight=False,
            )
        if outcome.failures:
            first = outcome.failures[0]
            Console(stderr=True).print(
                f"[bold red]{len(outcome.failures)} run(s) raised[/] (first: {first['id']}: {first['error']}); "
                f"see {outcome.store / 'failures.jsonl'}; a rerun retries them", highlight=False, soft_wrap=True,
            )
            raise typer.Exit(1)
