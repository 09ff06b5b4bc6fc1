"""Sweep files: a base scenario, a grid and zip of ``--set`` overrides and seeds, expanded into run specs.

A sweep file (docs/sweeps.md)::

    scenario: ../examples/dispersal-d1.yaml      # relative to the sweep file
    set: {classifier.model: oracle, duration_s: 30}
    grid: {protocol.stack: [esb, esi], network.loss.p: [0.0, 0.1]}
    zip: {robots.count: [5, 8], network.radius_m: [0.5, 0.7]}
    seeds: 3                                     # or a list: [0, 4, 9]
    metrics: [t_gt_s, sync.delta_s, messages.sent]

Every grid point (cartesian product of ``grid``, crossed with the rows of each ``zip`` group) and every
seed is one :class:`RunSpec`. Each spec is validated by loading its scenario before anything runs, and
carries the resolved scenario, so a worker needs no files. Its id hashes that scenario and the
overrides: stable across reruns and machines, which is how a rerun finds what already finished.
``run_spec`` is what a worker executes.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from ..errors import UserError
from ..scenario import load_scenario, parse_override, yamlio
from ..scenario.base import check_name
from .records import code_version, error_record, spec_record

#: Fields of summary.json that depend on the wall clock; everything else is deterministic.
WALL_CLOCK_FIELDS = ("wall_time_s", "real_time_factor", "wall_s")

#: Most runs one sweep or tune file may expand to (grid points x seeds); checked before any is built.
MAX_RUNS = 100_000

#: Metrics written to summary.csv when a sweep file names none (dotted paths into summary.json).
DEFAULT_METRICS = ("t_gt_s", "sync.delta_s", "sync.concluded", "messages.sent")


class RunSet(BaseModel):
    """What to run: a base scenario, fixed overrides, varied overrides and seeds (shared by sweep and tune files)."""

    model_config = ConfigDict(extra="forbid")

    name: str | None = Field(None, description="Name of the sweep (default: the file's stem).")
    description: str = ""
    scenario: str = Field(description="Base scenario file, relative to this file.")
    set: dict[str, Any] = Field(default_factory=dict, description="Fixed overrides, key.path: value.")
    grid: dict[str, list[Any]] | None = Field(None, description="Cartesian product: key.path: [values].")
    zip: dict[str, list[Any]] | list[dict[str, list[Any]]] | None = Field(
        None, description="Keys varied together (equal-length lists); a list of such groups is crossed."
    )
    seeds: int | list[int] | None = Field(None, description="A count (seeds 0..n-1) or a list; default the scenario's seed.")

    @field_validator("grid")
    @classmethod
    def _grid(cls, grid: dict[str, list[Any]] | None) -> dict[str, list[Any]] | None:
        if grid is not None and not grid:
            raise ValueError("empty grid: give at least one key with a list of values (or leave grid out)")
        for key, values in (grid or {}).items():
            if not values:
                raise ValueError(f"{key}: empty list of values")
        return grid

    @field_validator("zip")
    @classmethod
    def _zip(cls, zipped):
        groups = [zipped] if isinstance(zipped, dict) else list(zipped or [])
        for group in groups:
            if not group:
                raise ValueError("empty zip group")
            lengths = {key: len(values) for key, values in group.items()}
            if len(set(lengths.values())) > 1:
                raise ValueError(f"zipped lists differ in length: {lengths}")
            if 0 in lengths.values():
                raise ValueError(f"zipped lists are empty: {', '.join(lengths)}")
        return zipped

    @field_validator("name")
    @classmethod
    def _plain_name(cls, name: str | None) -> str | None:
        return None if name is None else check_name(name)

    @field_validator("seeds", mode="before")
    @classmethod
    def _seeds(cls, seeds: Any) -> Any:
        if isinstance(seeds, bool) or (isinstance(seeds, list) and any(isinstance(s, bool) for s in seeds)):
            raise ValueError("a seed is a number, not true/false")
        if isinstance(seeds, int) and not 1 <= seeds <= MAX_RUNS:
            raise ValueError(f"a seed count must be at least 1 and at most {MAX_RUNS}")
        if isinstance(seeds, list) and len(seeds) > MAX_RUNS:
            raise ValueError(f"more than {MAX_RUNS} seeds")
        return seeds

    @field_validator("seeds")
    @classmethod
    def _seed_values(cls, seeds: int | list[int] | None) -> int | list[int] | None:
        if isinstance(seeds, list):
            if not seeds:
                raise ValueError("empty list of seeds")
            if any(s < 0 for s in seeds) or len(set(seeds)) != len(seeds):
                raise ValueError("seeds must be distinct non-negative integers")
        return seeds

    def zip_groups(self) -> list[dict[str, list[Any]]]:
        return [self.zip] if isinstance(self.zip, dict) else list(self.zip or [])

    def seed_list(self) -> list[int | None]:
        if self.seeds is None:
            return [None]
        return list(range(self.seeds)) if isinstance(self.seeds, int) else list(self.seeds)

    def varied_keys(self) -> list[str]:
        keys = list(self.grid or {})
        for group in self.zip_groups():
            keys += list(group)
        return keys


class SweepFile(RunSet):
    """A sweep file: a run set plus the metrics its summary CSV extracts."""

    metrics: list[str] = Field(default_factory=lambda: list(DEFAULT_METRICS),
                               description="Dotted paths into summary.json, one summary.csv column each.")


@dataclass(frozen=True)
class RunSpec:
    """One run: its stable ``id``, the ``overrides`` applied to the base scenario, its ``seed``, the varied
    ``params`` (key: value, the CSV's columns) and the fully resolved ``scenario`` (a JSON-able dict)."""

    id: str
    overrides: tuple[str, ...]
    seed: int
    params: dict[str, Any]
    scenario: dict[str, Any] = field(repr=False)
    keep_dir: str | None = None  #: write the run directory here (``--keep-runs``)
    search_dirs: tuple[str, ...] = ()  #: where a module:Class protocol is also looked for (the base scenario's folder)


@dataclass
class Sweep:
    """A validated, expanded sweep file: ``specs`` in run order, ``metrics`` for the CSV."""

    name: str
    source: str
    base: str
    specs: list[RunSpec]
    metrics: list[str]
    param_keys: list[str]


def format_override(key: str, value: Any) -> str:
    """``key=value`` with the value written as one-line YAML, so ``parse_override`` reads back the same value."""
    text = yaml.safe_dump(value, default_flow_style=True, width=math.inf).strip()
    if text.endswith("\n..."):
        text = text[: -len("\n...")]
    elif text.endswith("..."):
        text = text[:-3].strip()
    return f"{key}={text}"


def read_run_set(path: Path, model: type[RunSet]) -> RunSet:
    """Parse and validate a sweep (or tune) file; a problem is a one-line UserError naming file and field."""
    data = yamlio.read_file(path)
    if not isinstance(data, dict):
        raise UserError("expected a mapping at the top level", source=str(path))
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise UserError(_one_line(exc), source=str(path)) from None


def _one_line(exc: ValidationError) -> str:
    """'field.path: what was expected' for the deepest error (union branch names left out)."""
    errors = exc.errors()
    err = max(errors, key=lambda e: len(e["loc"]))
    loc = ".".join(str(p) for p in err["loc"] if not (isinstance(p, str) and "[" in p))
    msg = "unknown key" if err["type"] == "extra_forbidden" else err["msg"].removeprefix("Value error, ")
    return f"{loc}: {msg}" if loc else msg


def _check_keys(run_set: RunSet, extra: list[str], source: str) -> None:
    """Every key is set by one section only, and no key is a prefix of another (order would matter); a
    command-line ``--set`` of a key the file's ``set:`` has replaces that entry."""
    extra_keys = [".".join(parse_override(o)[0]) for o in extra]
    keys = [k for k in run_set.set if k not in extra_keys] + run_set.varied_keys() + extra_keys
    seen: set[str] = set()
    for key in keys:
        if key == "seed":
            raise UserError("vary the seed with 'seeds:', not as an override", source=source, field="seed")
        if key in seen:
            raise UserError("set twice (in set, grid, zip or --set)", source=source, field=key)
        seen.add(key)
    for a, b in itertools.permutations(seen, 2):
        if b.startswith(a + "."):
            raise UserError(f"overlaps {a!r}: give one or the other", source=source, field=b)


def points(run_set: RunSet) -> list[dict[str, Any]]:
    """The varied parameters of every grid point, in order: grid product (last key fastest), crossed with each zip group's rows."""
    axes: list[list[dict[str, Any]]] = []
    for key, values in (run_set.grid or {}).items():
        axes.append([{key: v} for v in values])
    for group in run_set.zip_groups():
        keys = list(group)
        axes.append([dict(zip(keys, row)) for row in zip(*group.values())])
    return [dict(kv for part in combo for kv in part.items()) for combo in itertools.product(*axes)]


def count_runs(run_set: RunSet, source: str) -> int:
    """Grid points x seeds, computed from the list lengths alone; over MAX_RUNS is a UserError (nothing is built)."""
    n = len(run_set.seed_list()) if not isinstance(run_set.seeds, int) else run_set.seeds
    field_name = "seeds"
    for key, values in (run_set.grid or {}).items():
        n *= len(values)
        field_name = f"grid.{key}"
        if n > MAX_RUNS:
            break
    for group in run_set.zip_groups():
        n *= len(next(iter(group.values())))
        field_name = "zip"
    if n > MAX_RUNS:
        raise UserError(f"expands to {n} runs; at most {MAX_RUNS} per file", source=source, field=field_name)
    return n


def spec_id(scenario: dict[str, Any], overrides: tuple[str, ...]) -> str:
    """12 hex digits of SHA-256 over the resolved scenario and the overrides (canonical JSON)."""
    blob = json.dumps({"scenario": scenario, "overrides": list(overrides)}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:12]


def expand(run_set: RunSet, base_dir: Path, extra_overrides: list[str] = (), source: str = "<sweep>") -> list[RunSpec]:
    """Every (point, seed) as a validated RunSpec; a field the scenario lacks is a UserError naming the override."""
    extra = list(extra_overrides)
    _check_keys(run_set, extra, source)
    count_runs(run_set, source)
    base = base_dir / run_set.scenario
    extra_keys = {".".join(parse_override(o)[0]) for o in extra}  # --set wins over the file's set:
    fixed = [format_override(k, v) for k, v in run_set.set.items() if k not in extra_keys] + extra
    specs: list[RunSpec] = []
    seen: set[str] = set()
    for params in points(run_set):
        overrides = tuple(fixed + [format_override(k, v) for k, v in params.items()])
        try:
            scenario = load_scenario(base, overrides=overrides)
        except UserError as exc:
            varied = " ".join(format_override(k, v) for k, v in params.items()) or "(base)"
            raise UserError(f"run {varied}: {exc}", source=source) from None
        resolved = scenario.model_dump(mode="json")
        for seed in run_set.seed_list():
            data = dict(resolved, seed=resolved["seed"] if seed is None else seed)
            sid = spec_id(data, overrides)
            if sid in seen:
                continue
            seen.add(sid)
            specs.append(RunSpec(sid, overrides, int(data["seed"]), dict(params), data, search_dirs=(str(base.parent),)))
    return specs


def load_sweep(path: str | Path, extra_overrides: list[str] = ()) -> Sweep:
    """Read, validate and expand a sweep file (every run's scenario is loaded once here)."""
    path = Path(path)
    sweep_file = read_run_set(path, SweepFile)
    specs = expand(sweep_file, path.parent, extra_overrides, source=str(path))
    for metric in sweep_file.metrics:
        if not metric or any(not part for part in metric.split(".")):
            raise UserError(f"bad metric path {metric!r}", source=str(path), field="metrics")
    name = sweep_file.name or path.stem
    try:
        check_name(name)
    except ValueError as exc:
        raise UserError(f"{exc}; give the sweep a 'name:'", source=str(path), field="name") from None
    return Sweep(
        name=name, source=str(path), base=str(path.parent / sweep_file.scenario),
        specs=specs, metrics=list(sweep_file.metrics), param_keys=sweep_file.varied_keys(),
    )


def run_spec(spec: RunSpec) -> dict[str, Any]:
    """Simulate one spec (in whatever process runs it) and return its store record.

    A run whose rows would be large streams them to its run directory or a scratch one (:mod:`.scratch`),
    so they are not held in memory; its record is the same. A run that raises gives
    ``{"id", "error", "traceback"}`` instead of a summary, so one bad run does not stop a sweep.
    """
    from ..scenario import Scenario
    from ..pipeline.simulation import simulate
    from .scratch import stream_dir

    started = time.perf_counter()
    try:
        scenario = Scenario.model_validate(spec.scenario, context={"search_dirs": spec.search_dirs})
        with stream_dir(scenario, spec.keep_dir or None, spec.id) as out_dir:
            result = simulate(scenario, out_dir=out_dir)
            if spec.keep_dir:
                result.write(spec.keep_dir)
            record = spec_record(spec, result, time.perf_counter() - started)
    except Exception as exc:  # reported per run; the sweep goes on
        return error_record(spec, exc)
    return record


def deterministic(summary: dict[str, Any]) -> dict[str, Any]:
    """The summary without its wall-clock fields: equal for equal specs on any executor."""
    return {k: v for k, v in summary.items() if k not in WALL_CLOCK_FIELDS}


def _lost_record(spec: RunSpec, attempts: int, exc: BaseException) -> dict[str, Any]:
    """The failure record of a run whose worker died on every attempt (recorded in failures.jsonl)."""
    return {"id": spec.id, "error": f"worker lost on each of {attempts} attempts ({type(exc).__name__}: "
            f"{str(exc).splitlines()[0] if str(exc) else 'no message'})", "traceback": ""}


def _records(executor, todo: list[RunSpec], lockstep: int):
    """Each spec's record as its run (or its lockstep group) finishes."""
    from .executors import completed

    if lockstep <= 1:
        for _spec, record in completed(executor, run_spec, todo, on_lost=_lost_record):
            yield record
        return
    from .lockstep import lockstep_groups, run_group

    def lost(group, attempts, exc):
        return [_lost_record(spec, attempts, exc) for spec in group]

    for _group, records in completed(executor, run_group, lockstep_groups(todo, lockstep), on_lost=lost):
        yield from records


@dataclass
class SweepOutcome:
    """What ``run_sweep`` did: runs in the sweep, already finished before, run now, and those that raised."""

    store: Path
    total: int
    skipped: int
    ran: int
    failures: list[dict[str, Any]]


def run_sweep(sweep: Sweep, out_dir: str | Path, executor, *, keep_runs: bool = False,
              progress=None, lockstep: int = 0) -> SweepOutcome:
    """Run every spec of ``sweep`` not yet in the store at ``out_dir``, appending each record as it finishes.

    ``executor`` comes from ``executors.make_executor``; ``progress(finished, to_run, failed)`` is called
    before the first run and after each. With ``keep_runs`` each run directory goes to ``out_dir/runs/ID``.
    ``lockstep`` K >= 2 runs specs that differ only in seed K at a time in one worker, stepped together
    (:mod:`.lockstep`); the records are the same.
    """
    from dataclasses import replace

    from .store import ResultsStore

    if lockstep < 0:
        raise UserError("must be 0 (off) or a group size of at least 1", source="--lockstep")
    out = Path(out_dir).resolve()
    store = ResultsStore(out, sweep.metrics, sweep.param_keys).open()
    failures: list[dict[str, Any]] = []
    try:
        store.order = [spec.id for spec in sweep.specs]
        store.write_meta({
            "name": sweep.name, "source": sweep.source, "base": sweep.base, "metrics": sweep.metrics,
            "param_keys": sweep.param_keys, "code_version": code_version(),
            "runs": [{"id": s.id, "seed": s.seed, "params": s.params, "overrides": list(s.overrides)} for s in sweep.specs],
        })
        done = store.done()
        todo = [s for s in sweep.specs if s.id not in done]
        if keep_runs:
            todo = [replace(s, keep_dir=str(out / "runs" / s.id)) for s in todo]
        finished = 0
        if progress:
            progress(0, len(todo), 0)
        for record in _records(executor, todo, lockstep):
            if "error" in record:
                store.append_failure(record)
                failures.append(record)
            else:
                store.append(record)
            finished += 1
            if progress:
                progress(finished, len(todo), len(failures))
    finally:
        store.close()
    return SweepOutcome(out, len(sweep.specs), len(sweep.specs) - len(todo), len(todo), failures)
