"""``syncsbc scenario validate|schema|bounds|show``: check scenario files, print their JSON Schema and field bounds."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.console import Console


def register(app: typer.Typer) -> None:
    sub = typer.Typer(help="Validate scenario files and print their schema.", no_args_is_help=True)

    @sub.command("validate")
    def validate(
        files: list[Path] = typer.Argument(..., help="Scenario files to check."),
        set_: list[str] = typer.Option([], "--set", help="Override key.path=value (repeatable)."),
        max_memory: str = typer.Option(
            None, "--max-memory", help="Refuse a run estimated to need more memory (e.g. 8GiB; default: 80% of this machine's)."
        ),
    ) -> None:
        """Validate scenario files and estimate each run's events and peak memory; exit 2 on the first invalid one."""
        from ..scenario import load_scenario
        from ..scenario.budget import check_budget, describe, parse_size

        budget = None if max_memory is None else parse_size(max_memory)
        console = Console()
        for f in files:
            sc = load_scenario(f, overrides=set_)
            est = check_budget(sc, str(f), budget)
            console.print(f"[green]ok[/] {f}  ({sc.robots.count} robots, {sc.duration_s:g} s, {describe(est)})", highlight=False, soft_wrap=True)

    @sub.command("schema")
    def schema() -> None:
        """Print the JSON Schema of scenario files (for editors)."""
        from ..scenario import Scenario

        typer.echo(json.dumps(Scenario.model_json_schema(), indent=2))

    @sub.command("bounds")
    def bounds() -> None:
        """Print the bounds of every numeric scenario field (the table of docs/scenarios.md, as markdown)."""
        from ..scenario.bounds_table import markdown

        typer.echo(markdown(), nl=False)

    @sub.command("show")
    def show(
        file: Path = typer.Argument(None, help="Scenario file (default: built-in defaults)."),
        set_: list[str] = typer.Option([], "--set", help="Override key.path=value (repeatable)."),
    ) -> None:
        """Print the fully resolved scenario as YAML."""
        from ..scenario import dump_scenario, load_scenario

        typer.echo(dump_scenario(load_scenario(file, overrides=set_)), nl=False)

    app.add_typer(sub, name="scenario")
