"""``syncsbc plot RUN_DIR``: the run's metrics, messages, beliefs and faults over time as PNG, SVG or PDF."""

from __future__ import annotations

from pathlib import Path

import typer


def register(app: typer.Typer) -> None:
    @app.command("plot")
    def plot(
        run_dir: Path = typer.Argument(..., help="Run directory written by 'syncsbc run'."),
        out: Path = typer.Option(None, "--out", "-o", help="Figure to write, .png, .svg or .pdf (default: RUN_DIR/metrics.png)."),
        bands: str = typer.Option(
            None, "--bands", help="Bands to draw: 'builtin' or a bands JSON (default: the run's own)."
        ),
        panels: str = typer.Option(
            None, "--panels",
            help="Comma-separated panels, top to bottom order kept: metrics (all five) or scatter, radial_variance, "
                 "average_speed, angular_momentum, group_rotation; rates, latency; b, s, P (default: all the run has).",
        ),
        dpi: int = typer.Option(110, "--dpi", help="Resolution of a PNG, dots per inch."),
    ) -> None:
        """Plot swarm metrics with their bands, t_GT, messages, b and s with sync instants and Δ, fault windows."""
        from ..measure.bands import load_bands
        from ..report.plot import FORMATS, parse_panels, plot_run, save_figure
        from ..report.rundir import RunDir
        from .outdir import check_file_out

        check_file_out(out, default=run_dir / "metrics.png" if run_dir.is_dir() else None)
        run = RunDir(run_dir)
        target = out if out is not None else run.path / "metrics.png"
        if target.suffix.lower() not in FORMATS:
            from ..errors import UserError

            raise UserError(f"unknown figure format {target.suffix or '(none)'!r}; use one of {', '.join(FORMATS)}",
                            source=str(target))
        fig = plot_run(run, bands=None if bands is None else load_bands(bands), panels=parse_panels(panels))
        typer.echo(str(save_figure(fig, target, dpi=dpi)))
