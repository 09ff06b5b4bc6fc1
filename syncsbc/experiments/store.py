"""The results store of a sweep: one JSON line per finished run, and a summary CSV derived from it.

A store is a directory (docs/sweeps.md):

* ``results.jsonl``: one record per finished run (id, overrides, params, seed, summary, wall time,
  code version), appended by a single ``write`` of one whole line, then ``fsync``;
* ``summary.csv``: derived from the records (id, seed, varied parameters, wall time, the metrics),
  rewritten through a temporary file and ``os.replace``;
* ``sweep.json``: the expanded sweep (source file, metrics, every run's id and parameters), same way;
* ``failures.jsonl``: runs that raised (id, error, traceback), appended;
* ``.lock``: held with ``flock`` by the one process writing the store.

A SIGKILL can only cut the last line of ``results.jsonl`` short (a line is complete exactly when it
ends in a newline), and ``open`` cuts such a tail off; the replaced files are whole or old. So a
killed sweep loses at most its runs in flight, and a rerun rebuilds ``summary.csv`` from the records.
"""

from __future__ import annotations

import csv
import fcntl
import io
import json
import os
import time
from pathlib import Path
from typing import Any, Iterable

from ..core.jsonable import jsonable
from ..errors import UserError
from ..measure.records import extract, iter_records, read_records  # the record format, read below experiments

RESULTS = "results.jsonl"
SUMMARY = "summary.csv"
META = "sweep.json"
FAILURES = "failures.jsonl"
LOCK = ".lock"

#: Least time between two rewrites of summary.csv while a sweep runs, seconds.
CSV_INTERVAL_S = 1.0


def complete_size(path: Path, block: int = 1 << 16) -> int:
    """Bytes of ``path`` up to and including its last newline (0 if it has none)."""
    size = path.stat().st_size
    with open(path, "rb") as fh:
        end = size
        while end > 0:
            start = max(0, end - block)
            fh.seek(start)
            at = fh.read(end - start).rfind(b"\n")
            if at >= 0:
                return start + at + 1
            end = start
    return 0


def lock_directory(directory: Path) -> int:
    """Take the exclusive ``flock`` on ``directory/.lock`` (released when the fd closes or the process dies)."""
    fd = os.open(directory / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise UserError("another process is writing to this directory", source=str(directory)) from None
    return fd


def write_atomic(path: Path, text: str) -> None:
    """Replace ``path`` with ``text`` through a synced temporary file: readers see the old file or the new, whole."""
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    with open(tmp, "w", encoding="utf-8", newline="") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, (dict, list)):
        return json.dumps(value, separators=(",", ":"))
    return str(value)


class ResultsStore:
    """A sweep's results directory, opened for writing by one process at a time.

    ``rows`` maps each finished run's id to its summary.csv row (the first record, should an id ever
    appear twice); whole records stay on disk (``read_records``). ``order`` (run ids) and
    ``param_keys`` shape summary.csv.
    """

    def __init__(self, directory: str | Path, metrics: Iterable[str], param_keys: Iterable[str] = ()):
        self.directory = Path(directory)
        self.metrics = list(metrics)
        self.param_keys = list(param_keys)
        self.order: list[str] | None = None
        self.rows: dict[str, list[str]] = {}
        self._lock_fd: int | None = None
        self._fd: int | None = None
        self._csv_at = 0.0

    @property
    def results_path(self) -> Path:
        return self.directory / RESULTS

    def open(self) -> "ResultsStore":
        """Create the directory, take the lock, cut a torn last line, read the records."""
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UserError(f"cannot create the results store: {exc.strerror}", source=str(self.directory)) from None
        self._lock_fd = lock_directory(self.directory)
        path = self.results_path
        try:
            if path.exists():
                keep = complete_size(path)
                if keep < path.stat().st_size:
                    os.truncate(path, keep)
            for record in iter_records(path):
                self.rows.setdefault(record["id"], self.row(record))
        except BaseException:
            os.close(self._lock_fd)
            self._lock_fd = None
            raise
        self._fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        return self

    def done(self) -> set[str]:
        """Ids of the finished runs."""
        return set(self.rows)

    def append(self, record: dict[str, Any]) -> None:
        """Add one finished run: one line, written whole and synced, then (at most every CSV_INTERVAL_S) the CSV."""
        if self._fd is None:
            raise RuntimeError("store is not open")
        record = jsonable(record)
        data = (json.dumps(record, separators=(",", ":"), allow_nan=False) + "\n").encode()
        view = memoryview(data)
        while view:
            view = view[os.write(self._fd, view):]
        os.fsync(self._fd)
        self.rows.setdefault(record["id"], self.row(record))
        if time.monotonic() - self._csv_at >= CSV_INTERVAL_S:
            self.write_csv()

    def append_failure(self, failure: dict[str, Any]) -> None:
        """Note a run that raised (it stays unfinished, so a rerun tries it again)."""
        line = json.dumps(jsonable(failure), separators=(",", ":")) + "\n"
        with open(self.directory / FAILURES, "a", encoding="utf-8") as fh:
            fh.write(line)

    def write_meta(self, meta: dict[str, Any]) -> None:
        write_atomic(self.directory / META, json.dumps(jsonable(meta), indent=1) + "\n")

    def header(self) -> list[str]:
        return ["id", "seed", *self.param_keys, "wall_time_s", *self.metrics]

    def row(self, record: dict[str, Any]) -> list[str]:
        """One run's summary.csv row: id, seed, varied parameters, wall time, metrics (empty where missing)."""
        params, summary = record.get("params", {}), record.get("summary", {})
        return [record["id"], _cell(record.get("seed")), *(_cell(params.get(k)) for k in self.param_keys),
                _cell(record.get("wall_time_s")), *(_cell(extract(summary, m)) for m in self.metrics)]

    def csv_rows(self) -> list[list[str]]:
        """summary.csv: the header, then one row per run (in ``order`` when set, else as finished)."""
        ids = [i for i in self.order if i in self.rows] if self.order is not None else list(self.rows)
        return [self.header(), *(self.rows[i] for i in ids)]

    def write_csv(self) -> None:
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerows(self.csv_rows())
        write_atomic(self.directory / SUMMARY, buf.getvalue())
        self._csv_at = time.monotonic()

    def close(self) -> None:
        """Write the final CSV and release the lock."""
        if self._fd is not None:
            self.write_csv()
            os.close(self._fd)
            self._fd = None
        if self._lock_fd is not None:
            os.close(self._lock_fd)
            self._lock_fd = None

    def __enter__(self) -> "ResultsStore":
        return self.open() if self._fd is None else self

    def __exit__(self, *exc) -> None:
        self.close()
