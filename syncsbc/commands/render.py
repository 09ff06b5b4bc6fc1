"""``syncsbc render RUN_DIR``: an animated GIF of the robots, their headings and ToF rays."""

from __future__ import annotations

from pathlib import Path

import typer


def register(app: typer.Typer) -> None:
    @app.command("render")
    def render(
        run_dir: Path = typer.Argument(..., help="Run directory written by 'syncsbc run'."),
        out: Path = typer.Option(None, "--out", "-o", help="GIF to write (default: RUN_DIR/run.gif)."),
        fps: float = typer.Option(10.0, "--fps", help="GIF frames per second."),
        every: int = typer.Option(1, "--every", help="Draw every n-th robots.csv sample."),
        max_frames: int = typer.Option(300, "--max-frames", help="Most frames; samples are thinned evenly to fit."),
        links: bool = typer.Option(True, "--links/--no-links", help="Draw delivered messages (needs messages.csv)."),
        dpi: int = typer.Option(80, "--dpi", help="Resolution, dots per inch (the arena is about 5 inches wide)."),
    ) -> None:
        """Render the run as an animated GIF."""
        from ..report.render import render_gif

        from .outdir import check_file_out

        check_file_out(out, default=run_dir / "run.gif" if run_dir.is_dir() else None)
        path = render_gif(run_dir, out, fps=fps, every=every, max_frames=max_frames, links=links, dpi=dpi,
                          progress=True)
        typer.echo(str(path))
