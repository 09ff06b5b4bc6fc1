"""``syncsbc plot RUN_DIR``: the run's metrics (and messages, beliefs when present) over time as PNG."""

from __future__ import annotations

from pathlib import Path

import typer


def register(app: typer.Typer) -> None:
    @app.command("plot")
    def plot(
        run_dir: Path = typer.Argument(..., help="Run directory written by 'syncsbc run'."),
        out: Path = typer.Option(None, "--out", "-o", help="PNG to write (default: RUN_DIR/metrics.png)."),
        bands: str = typer.Option(
            None, "--bands", help="Bands to draw: 'builtin' or a bands JSON (default: the run's own)."
        ),
    ) -> None:
        """Plot swarm metrics over time with their bands, converged stretches and t_GT."""
        from ..measure.bands import load_bands
        from ..report.plot import plot_run

        path = plot_run(run_dir, out, bands=None if bands is None else load_bands(bands))
        typer.echo(str(path))
