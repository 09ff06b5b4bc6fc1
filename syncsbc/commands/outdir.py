"""Where a command writes: a run directory is never mixed with another run's files.

``syncsbc run --out DIR`` refuses a non-empty DIR unless ``--force``, which first removes the files a
run writes there (and the plot, animation and page made from them); other files stay. Checked before
anything is simulated.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import UserError
from .writable import ensure_writable_dir, ensure_writable_file

#: Files of a run directory (docs/results.md) and what plot, render and view derive from them.
RUN_FILES = (
    "scenario.yaml", "summary.json", "metrics.csv", "robots.csv", "tof.npz", "messages.csv", "beliefs.csv",
    "metrics.parquet", "robots.parquet", "messages.parquet", "beliefs.parquet",
    "metrics.png", "run.gif", "view.html",
)


def prepare_run_dir(out: Path, force: bool) -> None:
    """Check ``out`` can take a new run (refusing a non-empty directory without ``force``); with ``force``
    remove the run files it holds."""
    if out.exists() and not out.is_dir():
        raise UserError("exists and is not a directory", source=str(out))
    if not out.is_dir() or not any(out.iterdir()):
        ensure_writable_dir(out, "run directory")  # created now, written to after the run
        return
    if not force:
        raise UserError("directory is not empty: another run's files would mix with this one's; "
                        "use --force to replace them, or choose another --out", source=str(out))
    ensure_writable_dir(out, "run directory")
    for name in RUN_FILES:
        p = out / name
        if p.is_file() or p.is_symlink():
            p.unlink()


def check_file_out(out: Path | None, default: Path | None = None) -> None:
    """An output file option (plot, render, view) must not name a directory, and the file it names (or,
    without ``--out``, the ``default`` file beside the input) must be writable: checked before any work."""
    if out is not None and out.is_dir():
        raise UserError("is a directory; --out takes the file to write", source=str(out))
    target = out if out is not None else default
    if target is not None:
        ensure_writable_file(target)
