"""Where a sweep run streams its rows: its kept run directory, a scratch directory, or nowhere.

A run of a sweep, a reproduction or a tuning trial keeps only its record, but while it goes its robot
rows, ToF reads and message journal would grow with simulated time. So a run whose rows would exceed
:data:`syncsbc.pipeline.stream.AUTO_STREAM_BYTES` (:func:`~syncsbc.pipeline.stream.should_stream`, the
estimate ``syncsbc run`` uses) streams them, as ``syncsbc run`` does: into its run directory when the
sweep keeps it (``--keep-runs``), else into a scratch directory of :mod:`tempfile` (under ``TMPDIR``)
that is removed when the run is done with, whether it finished or raised. The summary, and so the
record, is the same either way (tests/test_sweep_stream.py).
"""

from __future__ import annotations

import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from ..pipeline.stream import should_stream
from ..scenario import Scenario


@contextmanager
def stream_dir(scenario: Scenario, keep_dir: str | None = None, label: str = "run") -> Iterator[Path | None]:
    """The ``out_dir`` to simulate ``scenario`` with (:class:`~syncsbc.pipeline.simulation.Simulation`):
    ``keep_dir`` when given (the run streams there only if its rows are large, and the directory is kept);
    else, for large rows, a fresh scratch directory (its name starts ``syncsbc-LABEL-``) removed on exit;
    else None (rows held in memory)."""
    if keep_dir is not None:
        yield Path(keep_dir)
    elif should_stream(scenario):
        with tempfile.TemporaryDirectory(prefix=f"syncsbc-{label}-") as tmp:
            yield Path(tmp)
    else:
        yield None


__all__ = ["stream_dir"]
