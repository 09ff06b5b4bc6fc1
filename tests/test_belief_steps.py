"""Each robot's own belief step function, kept from rows fed in blocks, measures as the shared time grid
does: the same sync and authors' metrics for any split of the rows, with rows overwritten at one time."""

import math

import numpy as np
import pytest

from syncsbc.measure.belief_steps import BeliefSteps
from syncsbc.measure.sync import (
    authors_metrics,
    belief_series,
    robots_authors_metrics,
    robots_sync_metrics,
    sync_metrics,
)

M = 3
N = 6


def log_rows(seed: int, rows: int = 300) -> np.ndarray:
    """Belief-log rows in time order on a coarse clock (so robots often log twice at one time)."""
    rng = np.random.default_rng(seed)
    t = np.sort(np.round(rng.uniform(0.0, 30.0, rows), 1))
    out = np.zeros((rows, 3 + 4 * M))
    out[:, 0], out[:, 1] = t, rng.integers(0, N, rows)
    out[:, 2 : 2 + 2 * M] = rng.uniform(0, 1, (rows, 2 * M))
    one_hot = np.eye(M, dtype=bool)[rng.integers(0, M, (rows, 2))] & (rng.uniform(0, 1, (rows, 2, 1)) < 0.7)
    out[:, 2 + 2 * M : 2 + 4 * M] = one_hot.reshape(rows, 2 * M)
    out[:, -1] = rng.uniform(0, 1, rows)
    return out


def same(a, b) -> bool:
    return all((math.isnan(x) and math.isnan(y)) or x == y for x, y in zip(np.ravel(a), np.ravel(b)))


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("block", [1, 7, 64, 1000])
def test_steps_from_blocks_measure_as_the_dense_grid(seed, block):
    rows = log_rows(seed)
    steps = BeliefSteps(N, M)
    for k in range(0, len(rows), block):
        steps.add(rows[k : k + block])
    assert steps.n_rows == len(rows)
    times, b, s = belief_series(rows, N, M)
    robots = steps.robots
    for i, (t_i, b_i, s_i) in enumerate(robots):
        assert np.all(np.diff(t_i) > 0)  # one value per time, the last row's
        k = np.searchsorted(t_i, times, side="right") - 1  # robot i's own step function on the grid
        on_grid = np.where((k >= 0)[:, None], b_i[np.maximum(k, 0)], False)
        assert np.array_equal(on_grid, b[i])
        assert np.array_equal(np.where((k >= 0)[:, None], s_i[np.maximum(k, 0)], False), s[i])
    rng = np.random.default_rng(seed + 100)
    mt = np.sort(rng.uniform(0.0, 32.0, 40))
    kinds = [("vote", "beacon")[j % 2] for j in range(40)]
    senders = rng.integers(0, N, 40)
    for t_gt in (0.0, 5.0, 12.35, 29.0):
        for y in range(M):
            dense = sync_metrics(times, b, s, t_gt, y, t_end=31.0, message_times=mt, message_kinds=kinds,
                                 message_bytes=np.full(40, 20))
            own = robots_sync_metrics(robots, M, t_gt, y, t_end=31.0, message_times=mt, message_kinds=kinds,
                                      message_bytes=np.full(40, 20))
            for field in dense.__dataclass_fields__:
                assert same(getattr(dense, field), getattr(own, field)) if isinstance(
                    getattr(dense, field), (float, np.ndarray)) else getattr(dense, field) == getattr(own, field), field
            a = authors_metrics(times, s, y, t_start=t_gt, t_end=31.0, message_times=mt, message_kinds=kinds,
                                message_senders=senders)
            o = robots_authors_metrics([(t, v) for t, _, v in robots], M, y, t_start=t_gt, t_end=31.0,
                                       message_times=mt, message_kinds=kinds, message_senders=senders)
            assert a == o


def test_a_robot_that_logs_nothing_has_an_empty_step_function():
    steps = BeliefSteps(3, M)
    rows = log_rows(0, 20)
    rows[:, 1] = 1
    steps.add(rows)
    t, b, s = steps.robots[0]
    assert t.shape == (0,) and b.shape == s.shape == (0, M)
    assert len(steps.robots[1][0]) > 0 and len(steps.robots) == 3
