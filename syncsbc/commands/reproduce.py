"""``syncsbc reproduce [NAME ...]``: run the paper's experiments and write report.md (docs/reproduce.md)."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console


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
        for name in chosen:  # every sweep validated before anything runs
            build_sweep(EXPERIMENTS[name], quick)
        out_dir = out if out is not None else Path("runs") / ("reproduce-quick" if quick else "reproduce")
        console = Console(stderr=True)
        started = time.perf_counter()
        results = {}
        with make_executor(workers, dask) as executor:
            for name in chosen:
                t0 = time.perf_counter()
                res = run_experiment(EXPERIMENTS[name], out_dir, executor, quick=quick)
                results[name] = res
                if not quiet:
                    console.print(f"{name}: {len(res.runs)} runs"
                                  f"{f', {res.failures} raised' if res.failures else ''} in {time.perf_counter() - t0:.0f} s",
                                  highlight=False)
            where = executor.where
        path = write_report(results, out_dir, quick=quick, wall_s=time.perf_counter() - started,
                            code_version=code_version(), where=where)
        typer.echo(str(path))
        if any(r.failures for r in results.values()):
            raise typer.Exit(1)
