"""A results store's records: one finished run per line of ``results.jsonl`` (docs/sweeps.md).

Read here, below the experiments that write them, so reports and viewers read stores through the
same checks: a line cut short by a kill is not a record, and a malformed line is one
:class:`~syncsbc.errors.UserError` naming the file, line and field.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

from ..errors import UserError


@dataclass(frozen=True)
class RunRecord:
    """One record, typed: its ``summary`` stays the run's summary.json object, read by dotted paths."""

    id: str
    seed: int | None = None
    params: dict[str, Any] = field(default_factory=dict)
    summary: dict[str, Any] = field(default_factory=dict)
    overrides: list[str] = field(default_factory=list)
    wall_time_s: float | None = None

    @classmethod
    def of(cls, record: dict[str, Any]) -> "RunRecord":
        """The typed view of a record that :func:`check_record` accepted."""
        return cls(id=record["id"], seed=record.get("seed"), params=dict(record.get("params", {})),
                   summary=dict(record.get("summary", {})), overrides=list(record.get("overrides", [])),
                   wall_time_s=record.get("wall_time_s"))

    def value(self, path: str) -> Any:
        """The summary value at a dotted path (``sync.delta_s``, ``sync.segments.0.delta_s``), or None."""
        return extract(self.summary, path)


def run_records(path: str | Path) -> list[RunRecord]:
    """Every complete record of a ``results.jsonl`` as :class:`RunRecord`, in the order they were appended."""
    return [RunRecord.of(r) for r in iter_records(path)]


def extract(summary: dict[str, Any], path: str) -> Any:
    """The value at a dotted path of a summary (list items by index), or None where it does not exist."""
    node: Any = summary
    for part in path.split("."):
        if isinstance(node, dict) and part in node:
            node = node[part]
        elif isinstance(node, list) and part.lstrip("-").isdigit() and -len(node) <= int(part) < len(node):
            node = node[int(part)]
        else:
            return None
    return node


def iter_records(path: str | Path) -> Iterator[dict[str, Any]]:
    """Each complete record of a ``results.jsonl``, streamed (a torn last line is skipped, the file left alone)."""
    path = Path(path)
    if not path.exists():
        return
    with open(path, "rb") as fh:
        for number, line in enumerate(fh, start=1):
            if not line.endswith(b"\n"):
                return  # cut short by a kill: not a record
            if not line.strip():
                continue
            try:
                record = json.loads(line.decode("utf-8"))
            except UnicodeDecodeError:
                raise UserError(f"line {number} is not UTF-8 text (edited by hand?)", source=str(path)) from None
            except (json.JSONDecodeError, RecursionError):
                raise UserError(f"line {number} is not valid JSON (edited by hand?)", source=str(path)) from None
            yield check_record(record, number, path)


def check_record(record: Any, number: int, path: Path) -> dict[str, Any]:
    """``record`` if it has the shape of a store record; else a UserError naming the file, line and field."""

    def bad(why: str, field: str | None = None) -> UserError:
        return UserError(f"line {number}{f', field {field}' if field else ''}: {why}", source=str(path))

    if not isinstance(record, dict):
        raise bad(f"expected a record (a JSON object), got {type(record).__name__}")
    if not isinstance(record.get("id"), str) or not record["id"]:
        raise bad("a record needs a non-empty string id", "id")
    for key in ("params", "summary"):
        if key in record and not isinstance(record[key], dict):
            raise bad(f"expected an object, got {type(record[key]).__name__}", key)
    if "overrides" in record and not (isinstance(record["overrides"], list) and all(isinstance(o, str) for o in record["overrides"])):
        raise bad("expected a list of key=value strings", "overrides")
    seed = record.get("seed")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)):
        raise bad(f"expected an integer, got {seed!r:.40}", "seed")
    return record


def read_records(path: str | Path) -> list[dict[str, Any]]:
    """Every complete record of a ``results.jsonl``, in the order they were appended."""
    return list(iter_records(path))
