"""Run-directory tables as pandas DataFrames: one reader for a CSV file, CSV bytes or a Parquet file.

Every frame has its time column named ``time_s`` (seconds; an older ``messages.csv`` calls it ``t_s``), keeps
the file's other column names (units in docs/results.md) and reads integer columns with gaps (a send's
``receiver``) as pandas' nullable ``Int64``. pandas is imported on first use.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

from .columns import TIME_COLUMNS

#: Columns that hold integers (ids, counts, 0/1 flags) wherever they appear.
INTEGER_COLUMNS = ("robot", "msg_id", "sender", "receiver", "bytes", "duplicate", "detected", "converged")


def tidy(frame: Any) -> Any:
    """``frame`` with its time column named time_s and its integer columns as Int64 (in place; returned)."""
    for alias in TIME_COLUMNS[1:]:
        if alias in frame.columns and TIME_COLUMNS[0] not in frame.columns:
            frame.columns = [TIME_COLUMNS[0] if c == alias else c for c in frame.columns]
    for name in INTEGER_COLUMNS:
        if name in frame.columns and frame[name].dtype.kind in "fiu":
            frame[name] = frame[name].astype("Int64")
    return frame


def _csv_options(pd: Any) -> dict[str, Any]:
    """Numbers read back exactly as written (repr): pandas 3 does so by default, pandas 2 when asked."""
    return {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}


def read_frame(source: str | Path | bytes) -> Any:
    """A DataFrame from a CSV or Parquet path (by suffix) or from CSV bytes."""
    import pandas as pd

    if isinstance(source, (bytes, bytearray)):
        return tidy(pd.read_csv(io.BytesIO(source), **_csv_options(pd)))
    path = Path(source)
    if path.suffix == ".parquet":
        return tidy(pd.read_parquet(path))
    return tidy(pd.read_csv(path, **_csv_options(pd)))


def array_frame(columns: tuple[str, ...], rows: Any) -> Any:
    """A DataFrame from a (rows, len(columns)) array."""
    import pandas as pd

    return tidy(pd.DataFrame(rows, columns=list(columns)))


def records_frame(columns: tuple[str, ...], records: Any) -> Any:
    """A DataFrame from an iterable of row tuples (None: missing)."""
    import pandas as pd

    import numpy as np

    frame = pd.DataFrame.from_records(list(records), columns=list(columns))
    for name in frame.columns:  # None -> NaN, as a CSV's empty cell reads
        if frame[name].dtype == object:
            frame[name] = frame[name].where(frame[name].notna(), np.nan)
    return tidy(frame)
