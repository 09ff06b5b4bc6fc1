"""``syncsbc compare RUN_A RUN_B``: two runs' synchronization and message figures side by side."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import typer


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def register(app: typer.Typer) -> None:
    @app.command("compare")
    def compare(
        run_a: Path = typer.Argument(..., help="Run directory A (e.g. a live run's recorded/)."),
        run_b: Path = typer.Argument(..., help="Run directory B (e.g. the live run)."),
        as_json: bool = typer.Option(False, "--json", help="Print the rows as JSON."),
    ) -> None:
        """Δ, conclusion times, messages by kind, delivery ratio and latency percentiles of A and B, with B - A."""
        from rich.console import Console
        from rich.table import Table

        from ..live.compare import compare_runs

        rows = compare_runs(run_a, run_b)
        if as_json:
            typer.echo(json.dumps([r.to_json() for r in rows], indent=2))
            return
        table = Table(title=f"A = {run_a}   B = {run_b}")
        for col, justify in (("quantity", "left"), ("unit", "left"), ("A", "right"), ("B", "right"),
                             ("B - A", "right"), ("(B - A) / A", "right")):
            table.add_column(col, justify=justify, no_wrap=True)
        for r in rows:
            diff = _fmt(r.diff) if r.diff is not None else ("same" if r.same else "differs")
            rel = f"{100 * r.rel:+.1f}%" if r.rel is not None else ""
            table.add_row(r.name, r.unit, _fmt(r.a), _fmt(r.b), diff, rel)
        Console(width=None if sys.stdout.isatty() else 140).print(table)  # a pipe gets every column whole
