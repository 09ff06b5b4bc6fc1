"""What a run will cost before it starts: its events and its peak memory, estimated from the scenario.

The estimate is an upper-side sum of what grows with the run (per-robot rows, ToF samples, protocol steps,
message copies, belief rows) plus a fixed base (the interpreter, numpy, torch). Each part names the field
that drives it, so a refusal says what to change. ``scenario validate`` and ``run`` refuse a scenario whose
estimate exceeds the memory budget (default: 80% of this machine's physical memory; ``--max-memory``) or
:data:`MAX_EVENTS` events (hours of wall time at the kernel's measured rates).
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field

from ..errors import UserError

#: Most events (robot physics steps, sensor rays, control steps, protocol steps, message copies) one run may need.
MAX_EVENTS = 1e10
#: Memory every run needs whatever its size: Python, numpy, torch, pymunk, bytes.
BASE_BYTES = 400e6
#: Bytes held per recorded item (arrays, with the copies made when writing the files).
_ROW_BYTES = 9 * 8 * 3  # robots.csv: 9 float64 columns, buffered, concatenated, formatted
_TOF_BYTES = 3 * 8 * 2  # (robot, time, distance) per sample, buffered and split per robot
_METRIC_BYTES = 24 * 40  # one row of Python floats in a list
_COPY_BYTES = 250  # one journaled message copy
_BELIEF_BYTES = 8 * 4 * 3  # P, I, b, s per class per step, float64
_ROBOT_BYTES = 50e3  # bodies, shapes, protocol state, neighbour tables per robot


@dataclass
class Estimate:
    """Events and peak memory (bytes) of a run, with the part each field drives."""

    events: float
    memory_bytes: float
    event_parts: dict[str, float] = field(default_factory=dict)
    memory_parts: dict[str, float] = field(default_factory=dict)

    def biggest(self, parts: dict[str, float]) -> str:
        return max(parts, key=parts.get)


def machine_memory_bytes() -> float:
    """Physical memory of this machine, bytes (4 GiB where it cannot be read)."""
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return 4.0 * 2**30


def default_budget_bytes() -> float:
    """80% of the machine's physical memory."""
    return 0.8 * machine_memory_bytes()


_UNITS = {"": 1, "b": 1, "k": 1e3, "kb": 1e3, "m": 1e6, "mb": 1e6, "g": 1e9, "gb": 1e9, "t": 1e12, "tb": 1e12,
          "kib": 2**10, "mib": 2**20, "gib": 2**30, "tib": 2**40}


def parse_size(text: str) -> float:
    """'8GiB', '500MB', '2e9' -> bytes; UserError naming --max-memory otherwise."""
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:e[0-9]+)?)\s*([a-zA-Z]*)\s*", text or "")
    unit = m.group(2).lower() if m else None
    if not m or unit not in _UNITS:
        raise UserError(f"{text!r} is not a size like 8GiB, 500MB or 2e9 (bytes)", source="--max-memory")
    value = float(m.group(1)) * _UNITS[unit]
    if not 0 < value < 2**60:
        raise UserError("must be a positive size", source="--max-memory")
    return value


def _neighbours(sc) -> float:
    """Expected radio neighbours per robot: the swarm's density times the disc of the largest radius."""
    n = sc.robots.count
    w, h = sc.arena.size_for(n)
    radius = max([sc.network.radius_m, *(r.radius_m for r in sc.network.ranges)])
    share = min(1.0, math.pi * radius**2 / (w * h))
    return max(0.0, (n - 1) * share)


def estimate(sc) -> Estimate:
    """The events and peak memory of ``sc`` (a validated Scenario)."""
    n, t = sc.robots.count, sc.duration_s
    tick_hz = 1.0 / sc.physics.dt_s
    ev: dict[str, float] = {
        "physics.dt_s": n * t * tick_hz * sc.physics.iterations / 10,
        "sensor.rate_hz": n * t * min(sc.sensor.rate_hz, tick_hz) * sc.sensor.rays,
        "control.rate_hz": n * t * min(sc.control.rate_hz, tick_hz),
    }
    mem: dict[str, float] = {
        "robots.count": BASE_BYTES + n * _ROBOT_BYTES,
        "output.robots_rate_hz": n * t * sc.output.robots_rate_hz * _ROW_BYTES,
        "sensor.rate_hz": n * t * min(sc.sensor.rate_hz, tick_hz) * _TOF_BYTES,
        "metrics.rate_hz": t * sc.metrics.rate_hz * _METRIC_BYTES,
    }
    if sc.protocol.stack != "none":
        step_s = _step_s(sc.protocol)
        steps = n * t / step_s
        copies = 3 * steps * _neighbours(sc) * (1 + sc.network.duplicate_p)
        ev["protocol.consensus.step_s"] = steps
        ev["network.radius_m"] = copies
        mem["protocol.consensus.step_s"] = steps * 4 * _BELIEF_BYTES
        mem["network.radius_m"] = copies * _COPY_BYTES
    return Estimate(sum(ev.values()), sum(mem.values()), ev, mem)


def _step_s(protocol) -> float:
    """The smallest period (seconds) among the protocol section's ``*_s`` timers that run every step."""
    found = []

    def walk(section) -> None:
        for name in type(section).model_fields:
            value = getattr(section, name)
            if hasattr(type(value), "model_fields"):
                walk(value)
            elif name in ("step_s", "roll_s", "check_s") and isinstance(value, (int, float)) and value > 0:
                found.append(float(value))

    walk(protocol)
    return min(found) if found else 0.5


def _size(b: float) -> str:
    for unit, scale in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if b >= scale:
            return f"{b / scale:.1f} {unit}"
    return f"{b / 2**10:.0f} KiB"


def check_budget(sc, source: str, max_memory_bytes: float | None = None) -> Estimate:
    """The estimate of ``sc``; a UserError naming the field that dominates when it is over budget."""
    est = estimate(sc)
    budget = default_budget_bytes() if max_memory_bytes is None else max_memory_bytes
    if est.events > MAX_EVENTS:
        key = est.biggest(est.event_parts)
        raise UserError(f"the run needs about {est.events:.2g} events (at most {MAX_EVENTS:.0e}); "
                        f"{key} drives {est.event_parts[key]:.2g} of them", source=source, field=key)
    if est.memory_bytes > budget:
        key = est.biggest(est.memory_parts)
        raise UserError(f"the run needs about {_size(est.memory_bytes)} of memory, over the budget of {_size(budget)} "
                        f"(--max-memory); {key} drives {_size(est.memory_parts[key])} of it", source=source, field=key)
    return est


def describe(est: Estimate) -> str:
    """'~1.2e6 events, ~450 MiB' for the validate line."""
    return f"~{est.events:.2g} events, ~{_size(est.memory_bytes)}"
