"""``syncsbc calibrate RUN_DIR...``: fit convergence bands from run directories, optionally against
human-annotated stabilization times, and report each run's t_GT under the fitted bands."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table


def _run_dirs(paths: list[Path]) -> list[Path]:
    """The run directories named, a folder of run directories standing for those inside it."""
    from ..errors import UserError

    out: list[Path] = []
    for p in paths:
        if (p / "summary.json").is_file():
            out.append(p)
            continue
        inner = sorted(q for q in p.iterdir() if (q / "summary.json").is_file()) if p.is_dir() else []
        if not inner:
            raise UserError("not a run directory (no summary.json) nor a folder of them", source=str(p))
        out.extend(inner)
    return out


def register(app: typer.Typer) -> None:
    @app.command("calibrate")
    def calibrate(
        run_dirs: list[Path] = typer.Argument(..., help="Run directories (or folders of them) to fit from."),
        annotations: Path = typer.Option(
            None, "--annotations", "-a", help="CSV with header run,stabilized_s: human-annotated stabilization times."
        ),
        out: Path = typer.Option(Path("bands.json"), "--out", "-o", help="Bands JSON to write."),
        metric: list[str] = typer.Option(
            [], "--metric", "-m", help="Metric to band (repeatable; default scatter, radial_variance, average_speed)."
        ),
        tail_frac: float = typer.Option(0.5, "--tail-frac", help="Stabilized tail: this last fraction of each episode."),
        coverage: float = typer.Option(0.98, "--coverage", help="Central fraction of tail samples each band covers."),
        margin: float = typer.Option(
            0.25, "--margin", help="Pad each band per side by this fraction of max(its width, its median)."
        ),
        hold_s: float = typer.Option(
            None, "--hold-s", help="Hold time, seconds (default: 5 s, or fitted when annotations are given)."
        ),
        base: str = typer.Option(
            "builtin", "--base", help="Bands to copy for behaviors without runs: 'builtin', a bands JSON, or 'none'."
        ),
    ) -> None:
        """Fit convergence bands per behavior and report t_GT per run."""
        from ..measure.bands import load_bands
        from ..measure.calibrate import PAPER_METRICS, attach_annotations, episodes_from_runs, read_annotations, report
        from ..measure.calibrate import calibrate as fit
        from ..report.rundir import RunDir

        from .writable import ensure_writable_file

        ensure_writable_file(out, "bands file")  # before reading a single run
        paths = _run_dirs(run_dirs)
        runs = [RunDir(p) for p in paths]
        names = [r.name for r in runs]
        if len(set(names)) != len(names):
            from ..errors import UserError

            dup = sorted({n for n in names if names.count(n) > 1})
            raise UserError(f"two run directories share the name {dup[0]!r}; give distinct ones")
        episodes = episodes_from_runs(runs)
        if annotations is not None:
            attach_annotations(episodes, read_annotations(annotations), dict(zip(names, paths)), source=str(annotations))
        bands = fit(
            episodes,
            tuple(metric) or PAPER_METRICS,
            tail_frac=tail_frac,
            coverage=coverage,
            margin=margin,
            hold_s=hold_s,
            base=None if base == "none" else load_bands(base),
            runs=names,
        )
        if annotations is not None:
            bands = replace(bands, fit={**bands.fit, "annotations": str(annotations)})
        out.parent.mkdir(parents=True, exist_ok=True)
        bands.save(out)

        console = Console()
        bt = Table(title="fitted bands", title_justify="left")
        for col in ("behavior", "hold (s)", "bands"):
            bt.add_column(col)
        for b in bands.fit.get("fitted_behaviors", []):
            bb = bands[b]
            text = ", ".join(
                f"{'|' + m + '|' if band.abs else m} in [{band.lo:.4g}, {band.hi:.4g}]" for m, band in bb.bands.items()
            )
            bt.add_row(b, f"{bb.hold_s:g}", text)
        console.print(bt)
        rt = Table(title="t_GT per run under the fitted bands", title_justify="left")
        for col in ("run", "behavior", "t_GT (s)", "annotated (s)", "error (s)"):
            rt.add_column(col, justify="left" if col in ("run", "behavior") else "right")
        fmt = lambda x: "-" if x is None else f"{x:.2f}"  # noqa: E731
        for row in report(bands, episodes):
            rt.add_row(row.episode, row.behavior, "never" if row.t_gt_s is None else fmt(row.t_gt_s),
                       fmt(row.annotation_s), fmt(row.error_s))
        console.print(rt)
        if "mean_abs_error_s" in bands.fit:
            for b, e in bands.fit["mean_abs_error_s"].items():
                console.print(f"{b}: mean |t_GT - annotation| = {e:.2f} s", highlight=False)
        console.print(f"wrote {out}", highlight=False)
