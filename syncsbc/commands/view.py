"""``syncsbc view RUN_DIR``: a run directory or a sweep store as one self-contained interactive HTML page."""

from __future__ import annotations

from pathlib import Path

import typer


def register(app: typer.Typer) -> None:
    @app.command("view")
    def view(
        path: Path = typer.Argument(..., help="Run directory ('syncsbc run') or sweep store ('syncsbc sweep')."),
        out: Path = typer.Option(None, "--out", "-o", help="HTML file to write (default: PATH/view.html)."),
    ) -> None:
        """Write an HTML page (data and script inside, no server or network needed) to open in a browser."""
        from ..report.view import write_view
        from .outdir import check_file_out

        check_file_out(out, default=path / "view.html" if path.is_dir() else None)
        typer.echo(str(write_view(path, out)))
