"""Hypothesis strategies for driving protocols: probability vectors, schedules, connected graphs, boot offsets."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from syncsbc.scenario.behavior import ControlConfig

from .graphs import StaticGraph

#: The simulator's default boot jitter (``control.boot_jitter_s``), s: robots boot at seeded times in [0, this].
BOOT_JITTER_S = float(ControlConfig.model_fields["boot_jitter_s"].default)


def probability_vectors(n_classes: int) -> st.SearchStrategy[tuple[float, ...]]:
    """Points of the simplex: arbitrary ones, and ones peaked on a class (which beliefs need)."""
    raw = st.lists(st.floats(0.0, 1.0, allow_nan=False), min_size=n_classes, max_size=n_classes).filter(
        lambda xs: sum(xs) > 1e-6
    )
    arbitrary = raw.map(lambda xs: tuple(float(x) for x in np.asarray(xs) / np.sum(xs)))

    def peaked(args: tuple[int, float]) -> tuple[float, ...]:
        k, mass = args
        rest = (1.0 - mass) / (n_classes - 1)
        return tuple(mass if i == k else rest for i in range(n_classes))

    peak = st.tuples(st.integers(0, n_classes - 1), st.floats(0.5, 1.0)).map(peaked)
    return st.one_of(peak, arbitrary)


def operations(n_robots: int, n_classes: int) -> st.SearchStrategy[tuple]:
    """One schedule operation (see ``syncsbc.testing.driver``); deliveries are the most frequent."""
    tick = st.tuples(st.just("tick"), st.floats(0.01, 1.5).map(lambda x: round(x, 3)))
    predict = st.tuples(st.just("predict"), st.integers(0, n_robots - 1), probability_vectors(n_classes))
    deliver = st.tuples(st.just("deliver"), st.integers(0, 12), st.integers(0, n_robots - 1))
    restart = st.tuples(st.just("restart"), st.integers(0, n_robots - 1))
    run = st.tuples(st.just("run"), probability_vectors(n_classes), st.floats(0.5, 20.0).map(lambda x: round(x, 1)))
    echo = st.tuples(st.just("echo"), st.integers(0, 12))
    redeliver = st.tuples(st.just("redeliver"), st.integers(1, 12))
    return st.one_of(run, tick, predict, deliver, tick, predict, deliver, deliver, run, restart, echo, redeliver)


def schedules(n_robots: int = 3, n_classes: int = 3, max_ops: int = 60) -> st.SearchStrategy[list[tuple]]:
    """Lists of operations: calm spells, timers, predictions, deliveries (with losses, duplicates,
    reorderings), restarts, echoes of a robot's own broadcasts (``("echo", k)``) and bursts delivered
    again (``("redeliver", k)``); the last two are run by ``syncsbc.testing.collect``."""
    return st.lists(operations(n_robots, n_classes), min_size=1, max_size=max_ops)


@st.composite
def connected_graphs(draw, min_robots: int = 2, max_robots: int = 6) -> StaticGraph:
    """Random connected graphs: a random spanning tree plus random extra edges."""
    n = draw(st.integers(min_robots, max_robots))
    edges = []
    for i in range(1, n):
        edges.append((draw(st.integers(0, i - 1)), i))
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    extra = draw(st.lists(st.sampled_from(pairs), max_size=len(pairs))) if pairs else []
    return StaticGraph(n, tuple(edges) + tuple(extra))


def boot_offsets(n_robots: int, max_s: float = BOOT_JITTER_S) -> st.SearchStrategy[tuple[float, ...]]:
    """Per-robot boot times, s (robot i boots at the i-th): out of phase within [0, max_s) as the
    simulator's ``control.boot_jitter_s`` spreads them, robot i at ((i / n + u_i) mod 1) max_s with u_i
    drawn in [0, 1) (uniform for uniform u; every u_i = 0, the first case hypothesis tries, spreads the
    boots evenly), or every robot at 0 (lockstep). A failure shrinks to lockstep when it happens there
    too, else towards the even spread. Rounded to 1 ms."""
    n = int(n_robots)
    lockstep = st.just((0.0,) * n)
    if max_s <= 0 or n < 2:
        return lockstep

    def spread(us: list[float]) -> tuple[float, ...]:
        return tuple(round(((i / n + u) % 1.0) * max_s, 3) for i, u in enumerate(us))

    phases = st.lists(st.floats(0.0, 1.0, exclude_max=True, allow_nan=False), min_size=n, max_size=n)
    return st.one_of(phases.map(spread), lockstep)
