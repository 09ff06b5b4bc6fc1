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
(tests/test_sweep_lockstep.py). A group holds its runs' results in memory together: K times one run's peak.
"""

from __future__ import annotations

import json
import time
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
    from ..pipeline.simulation import Simulation
    from ..scenario import Scenario

    if ticks < 1:
        raise ValueError("ticks must be at least 1")
    records: list[dict[str, Any] | None] = [None] * len(specs)
    live: list[list[Any]] = []  # [index, spec, simulation, seconds spent on it]
    for i, spec in enumerate(specs):
        started = time.perf_counter()
        try:
            sim = Simulation(Scenario.model_validate(spec.scenario, context={"search_dirs": spec.search_dirs}))
            sim.start()
        except Exception as exc:  # reported per run; the group goes on
            records[i] = error_record(spec, exc)
            continue
        live.append([i, spec, sim, time.perf_counter() - started])

    if live:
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
                    continue
                entry[3] += time.perf_counter() - started
            if until >= end:
                break
            step += 1

    while live:
        i, spec, sim, spent = live.pop(0)  # dropped when done: finished runs need not stay in memory
        started = time.perf_counter()
        try:
            result = sim.finish()
            if spec.keep_dir:
                result.write(spec.keep_dir)
        except Exception as exc:
            records[i] = error_record(spec, exc)
            continue
        records[i] = spec_record(spec, result, spent + time.perf_counter() - started)
    return records  # type: ignore[return-value]


__all__ = ["group_key", "lockstep_groups", "run_group"]
