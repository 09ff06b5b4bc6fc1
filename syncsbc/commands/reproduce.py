"""``syncsbc reproduce [NAME ...]``: run the paper's experiments and write report.md (docs/reproduce.md)."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn


def _pending(sweep, store: Path) -> int:
    """How many of ``sweep``'s runs the store at ``store`` does not hold yet."""
    from ..experiments.store import read_records

    results = store / "results.jsonl"
    done = {r["id"] for r in read_records(results)} if results.is_file() else set()
    return sum(1 for spec in sweep.specs if spec.id not in done)


def register(app: typer.Typer) -> None:
    @app.command("reproduce")
    def reproduce(
        names: list[str] = typer.Argument(None, help="Experiments to run (default: all); see --list."),
        quick: bool = typer.Option(False, "--quick", help="Shrink every experiment to fit CI (one seed, oracle, short)."),
        workers: int = typer.Option(1, "--workers", "-w", help="Runs at once (local processes; LocalCluster size with --dask local)."),
        dask: str = typer.Option(None, "--dask", help="Run on Dask: tcp://HOST:PORT, or 'local'."),
        out: Path = typer.Option(None, "--out", "-o", help="Report and stores directory (default runs/reproduce[-quick])."),
        list_: bool = typer.Option(False, "--list", help="List the experiments and the claims they check; run nothing."),
        quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress lines."),
    ) -> None:
        """Run the named experiments (stores under OUT, finished runs skipped) and write OUT/report.md."""
        import time

        from ..errors import UserError
        from ..experiments.executors import make_executor
        from ..experiments.claims import CLAIMS
        from ..experiments.registry import EXPERIMENTS, build_sweep
        from ..experiments.runner import run_experiment
        from ..experiments.report import write_report
        from ..experiments.sweep import code_version

        if list_:
            for e in EXPERIMENTS.values():
                checks = [c.key for c in CLAIMS if e.name in c.needs + c.optional]
                typer.echo(f"{e.name:20s} {e.file:24s} {', '.join(checks) or '(beyond the paper)'}")
            return
        chosen = list(names) if names else list(EXPERIMENTS)
        unknown = [n for n in chosen if n not in EXPERIMENTS]
        if unknown:
            raise UserError(f"unknown experiment {', '.join(unknown)} (known: {', '.join(EXPERIMENTS)})")
        sweeps = {name: build_sweep(EXPERIMENTS[name], quick) for name in chosen}  # all validated before any runs
        out_dir = out if out is not None else Path("runs") / ("reproduce-quick" if quick else "reproduce")
        pending = {name: _pending(sw, out_dir / name) for name, sw in sweeps.items()}
        console = Console(stderr=True)
        started = time.perf_counter()
        results = {}
        with make_executor(workers, dask) as executor, Progress(
            TextColumn("[bold]reproduce[/] {task.fields[name]}"), BarColumn(), MofNCompleteColumn(),
            TextColumn("{task.fields[failed]}"), TimeElapsedColumn(), TextColumn("eta"), TimeRemainingColumn(),
            console=console, disable=quiet,
        ) as bar:
            # one bar over every run of every chosen experiment (runs already stored are not counted)
            task = bar.add_task("runs", total=sum(pending.values()), name="", failed="")
            done_before, failed_before = 0, 0
            for name in chosen:
                t0 = time.perf_counter()

                def progress(done: int, total: int, failed: int, name=name) -> None:
                    bar.update(task, completed=done_before + done, name=name,
                               failed=f"[red]{failed_before + failed} raised[/]" if failed_before + failed else "")

                res = run_experiment(EXPERIMENTS[name], out_dir, executor, quick=quick, progress=progress)
                results[name] = res
                done_before += pending[name]
                failed_before += res.failures
                bar.update(task, completed=done_before)
                if not quiet:
                    bar.console.print(f"{name}: {len(res.runs)} runs"
                                      f"{f', {res.failures} raised' if res.failures else ''} in {time.perf_counter() - t0:.0f} s",
                                      highlight=False)
            where = executor.where
        path = write_report(results, out_dir, quick=quick, wall_s=time.perf_counter() - started,
                            code_version=code_version(), where=where)
        typer.echo(str(path))
        if any(r.failures for r in results.values()):
            raise typer.Exit(1)
