"""``syncsbc results schema``: print the JSON Schema of a run directory's summary.json (docs/results.md)."""

from __future__ import annotations

import json

import typer


def register(app: typer.Typer) -> None:
    sub = typer.Typer(help="Describe the files of a run directory.", no_args_is_help=True)

    @sub.command("schema")
    def schema() -> None:
        """Print the JSON Schema of summary.json (draft 2020-12)."""
        from ..measure.summary import json_schema

        typer.echo(json.dumps(json_schema(), indent=2))

    app.add_typer(sub, name="results")
