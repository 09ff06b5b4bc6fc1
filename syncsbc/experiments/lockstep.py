"""Lockstep sweeps: runs of one scenario that differ only in seed, stepped together in one process.

``syncsbc sweep FILE --lockstep K`` (``run_sweep(..., lockstep=K)``) groups the specs still to run by
everything but their seed (resolved scenario, overrides, module search folders) into groups of at most
``K``, in sweep order, and hands each group to one worker as one call, :func:`run_group`. The group's
simulations are built one after another, then their kernels are advanced in turn, ``ticks`` physics ticks
at a time, so that they progress together, and finished one after another. A spec whose scenario no other
spec shares (another grid point) is a group of one: it runs as it would alone.

Each simulation keeps its own SimPy environment, world, random streams and on-board part; pausing an
environment between events and resuming it later processes the same events in the same order, so every run's
record (less the wall-clock fields) and run directory are those of the run executed alone
(tests/test_sweep_lockstep.py). Each run whose rows would be large streams them to its own run or scratch
directory (:mod:`.scratch`), as it would alone; what a group holds in memory together is K times the rest
of one run's state.
"""

from __future__ import annotations

import json
import time
from contextlib import ExitStack
from typing import Any, Sequence

from .records import error_record, spec_record


def group_key(spec) -> str:
    """What the specs (:class:`~.sweep.RunSpec`) of one lockstep group share: all that defines a run but its seed."""
    scenario = {k: v for k, v in spec.scenario.items() if k != "seed"}
    return json.dumps({"scenario": scenario, "overrides": list(spec.overrides), "search": list(spec.search_dirs),
                       "keep": spec.keep_dir is not None}, sort_keys=True, separators=(",", ":"))


def lockstep_groups(specs: Sequence[Any], size: int) -> list[tuple[Any, ...]]:
    """``specs`` in groups of at most ``size`` that differ only in seed, ordered by each group's first spec;
    within a group the specs keep their order."""
    if size < 1:
        raise ValueError("a lockstep group holds at least one run")
    by_key: dict[str, list[list[RunSpec]]] = {}
    order: list[list[RunSpec]] = []
    for spec in specs:
        chunks = by_key.setdefault(group_key(spec), [])
        if not chunks or len(chunks[-1]) == size:
            chunks.append([])
            order.append(chunks[-1])
        chunks[-1].append(spec)
    return [tuple(group) for group in order]


def run_group(specs: Sequence[Any], ticks: int = 1) -> list[dict[str, Any]]:
    """Simulate the specs of one group in lockstep, ``ticks`` physics ticks at a time; their store records in
    the group's order. A run that raises gets an error record (as :func:`.sweep.run_spec` gives) and the others
    go on. Each record's ``wall_time_s`` is the time spent on that run alone (build, its steps, results,
    writing), seconds."""
    if ticks < 1:
        raise ValueError("ticks must be at least 1")
    records: list[dict[str, Any] | None] = [None] * len(specs)
    live: list[list[Any]] = []  # [index, spec, simulation, seconds spent on it, its scratch directory]
    try:
        for i, spec in enumerate(specs):
            entry = _start(spec)
            if isinstance(entry, dict):
                records[i] = entry
            else:
                live.append([i, spec, *entry])
        _advance(live, records, ticks)
        while live:
            i, spec, sim, spent, scratch = live.pop(0)  # dropped when done: finished runs need not stay in memory
            started = time.perf_counter()
            with scratch:
                try:
                    result = sim.finish()
                    if spec.keep_dir:
                        result.write(spec.keep_dir)
                    records[i] = spec_record(spec, result, spent + time.perf_counter() - started)
                except Exception as exc:
                    records[i] = error_record(spec, exc)
    finally:
        for entry in live:  # only when something above escaped (Ctrl-C): scratch directories go anyway
            entry[4].close()
    return records  # type: ignore[return-value]


def _start(spec) -> tuple[Any, float, ExitStack] | dict[str, Any]:
    """Build and start the simulation of ``spec``: (simulation, seconds spent, the stack holding its
    scratch directory), or the run's error record."""
    from ..pipeline.simulation import Simulation
    from ..scenario import Scenario
    from .scratch import stream_dir

    started = time.perf_counter()
    scratch = ExitStack()
    try:
        scenario = Scenario.model_validate(spec.scenario, context={"search_dirs": spec.search_dirs})
        sim = Simulation(scenario, scratch.enter_context(stream_dir(scenario, spec.keep_dir or None, spec.id)))
        sim.start()
    except Exception as exc:  # reported per run; the group goes on
        scratch.close()
        return error_record(spec, exc)
    return sim, time.perf_counter() - started, scratch


def _advance(live: list[list[Any]], records: list[dict[str, Any] | None], ticks: int) -> None:
    """Advance the ``live`` entries in turn, ``ticks`` physics ticks at a time, to the group's end; an entry
    whose run raises is closed, removed and given its error record."""
    if not live:
        return
    dt = max(entry[2].scenario.physics.dt_s for entry in live)
    end = max(entry[2].kernel.end_s for entry in live)
    step = 1
    while live:
        # half a tick past the last tick of this slice: never on a tick's own time
        until = min((step * ticks + 0.5) * dt, end)
        for entry in list(live):
            started = time.perf_counter()
            try:
                entry[2].kernel.advance(until)
            except Exception as exc:
                records[entry[0]] = error_record(entry[1], exc)
                live.remove(entry)
                entry[4].close()
                continue
            entry[3] += time.perf_counter() - started
        if until >= end:
            break
        step += 1


__all__ = ["group_key", "lockstep_groups", "run_group"]
