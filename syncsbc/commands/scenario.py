"""``syncsbc scenario validate|schema|show``: check scenario files and print their JSON Schema."""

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
    ) -> None:
        """Validate scenario files; exit 2 on the first invalid one."""
        from ..scenario import load_scenario

        console = Console()
        for f in files:
            sc = load_scenario(f, overrides=set_)
            console.print(f"[green]ok[/] {f}  ({sc.robots.count} robots, {sc.duration_s:g} s)", highlight=False)

    @sub.command("schema")
    def schema() -> None:
        """Print the JSON Schema of scenario files (for editors)."""
        from ..scenario import Scenario

        typer.echo(json.dumps(Scenario.model_json_schema(), indent=2))

    @sub.command("show")
    def show(
        file: Path = typer.Argument(None, help="Scenario file (default: built-in defaults)."),
        set_: list[str] = typer.Option([], "--set", help="Override key.path=value (repeatable)."),
    ) -> None:
        """Print the fully resolved scenario as YAML."""
        from ..scenario import dump_scenario, load_scenario

        typer.echo(dump_scenario(load_scenario(file, overrides=set_)), nl=False)

    app.add_typer(sub, name="scenario")
