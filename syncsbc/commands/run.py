"""``syncsbc run FILE``: simulate one scenario and write its run directory."""

from __future__ import annotations

from datetime import datetime
from pathlib import Path

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from ..measure.summary import Summary


def default_run_dir(name: str, seed: int) -> Path:
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{name}-s{seed}-{stamp}"


def summary_table(summary: Summary, out: Path) -> Table:
    table = Table(title=f"run {summary.name or ''}", show_header=False)
    table.add_column("field", style="bold")
    table.add_column("value")
    rows = [
        ("robots", summary.robots),
        ("seed", summary.seed),
        ("behavior", f"{summary.behavior} ({summary.controller})"),
        ("duration", f"{summary.duration_s:g} s"),
        ("wall time", f"{summary.wall_time_s:.2f} s"),
        ("real-time factor", f"{summary.real_time_factor:.1f}x"),
        ("t_GT", "not converged" if summary.t_gt_s is None else f"{summary.t_gt_s:.2f} s"),
    ]
    if summary.messages is not None:
        rows.append(("messages sent", summary.messages.sent))
    if summary.sync is not None and summary.sync.delta_s is not None:
        rows.append(("sync delay", f"{summary.sync.delta_s:.3f} s"))
    rows.append(("run directory", str(out)))
    for k, v in rows:
        table.add_row(k, str(v))
    return table


def register(app: typer.Typer) -> None:
    @app.command("run")
    def run(
        file: Path = typer.Argument(None, help="Scenario file (default: the built-in defaults, 8 robots on A1)."),
        out: Path = typer.Option(None, "--out", "-o", help="Run directory (default: runs/NAME-sSEED-TIME)."),
        seed: int = typer.Option(None, "--seed", help="Root seed (overrides the scenario's)."),
        set_: list[str] = typer.Option([], "--set", help="Override key.path=value (repeatable)."),
        as_json: bool = typer.Option(False, "--json", help="Print summary.json to stdout instead of a table."),
        quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
        force: bool = typer.Option(False, "--force", help="Reuse a non-empty --out: remove the run files it holds first."),
        parquet: bool = typer.Option(False, "--parquet", help="Also write the tables as NAME.parquet (smaller, faster to load as DataFrames)."),
        stream: bool = typer.Option(None, "--stream/--no-stream", help="Write robots.csv, tof.npz and messages.csv while the run goes, in bounded memory (default: when the rows would exceed 64 MiB)."),
    ) -> None:
        """Simulate a scenario and write scenario.yaml, summary.json, metrics.csv, robots.csv, tof.npz."""
        from ..scenario import load_scenario
        from .outdir import prepare_run_dir
        from ..scenario.budget import check_budget
        from ..pipeline.simulation import simulate

        scenario = load_scenario(file, overrides=set_, seed=seed)
        check_budget(scenario, str(file) if file is not None else "<defaults>")  # events and memory, before anything
        out_dir = out if out is not None else default_run_dir(scenario.name, scenario.seed)
        prepare_run_dir(out_dir, force)  # before simulating: a refused --out costs nothing
        console = Console(stderr=True)
        from rich.markup import escape

        from ..learn.card import check_scenario, warning_line

        ranges, outside = check_scenario(scenario)  # before the run, in one line; summary.json records it too
        if outside:
            console.print(f"[bold yellow]warning:[/] {escape(warning_line(outside, ranges))}", highlight=False,
                          soft_wrap=True)
        if quiet or as_json:
            result = simulate(scenario, out_dir=out_dir, stream=stream)
        else:
            with Progress(
                TextColumn("[bold]simulating[/]"), BarColumn(), TextColumn("{task.fields[t]}"),
                TimeRemainingColumn(), console=console, transient=True,
            ) as bar:
                task = bar.add_task("sim", total=scenario.duration_s, t="")

                def progress(now: float, total: float) -> None:
                    bar.update(task, completed=now, t=f"{now:.0f}/{total:g} s")

                result = simulate(scenario, progress=progress, out_dir=out_dir, stream=stream)
        result.write(out_dir)
        if parquet:
            from ..report.frames import write_parquet

            write_parquet(out_dir, keep_csv=True)
        if as_json:
            typer.echo(result.summary.dumps(), nl=False)
        else:
            Console().print(summary_table(result.summary, out_dir))
