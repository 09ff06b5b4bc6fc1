"""PureSH's random neighbour dropout (stage1/Puresh.py, ``puresh_algorithm``), from each robot's own stream.

At every step with at least one robot in range, the authors draw a fraction f from {0, 0.1, 0.2, 0.4}
and keep max(1, round(n (1 - f))) of the n robots, chosen at random without replacement, from one
generator seeded 42 that every robot of their node shares. Here each robot draws from its own
SplitMix64 stream, seeded by (``seed``, robot id): the same robot with the same inputs drops the same
neighbours, whatever the other robots do, and no global generator is touched.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from ..params import check, param

DROP_FRACTIONS = (0.0, 0.1, 0.2, 0.4)  #: the fractions of the in-range robots dropped, one drawn per step
_MASK = (1 << 64) - 1
_GOLDEN = 0x9E3779B97F4A7C15


@dataclass(frozen=True)
class DropoutParams:
    """PureSH's random neighbour dropout: each step drops 0, 10, 20 or 40 % of the neighbours (at least one kept)."""

    seed: int = param(42, "Seed of the robots' dropout streams, one per (seed, robot id) (authors: one shared stream, seed 42).",
                      ge=0, le=2**32 - 1)

    def __post_init__(self) -> None:
        check(self)


class SplitMix64:
    """A small deterministic generator of 64-bit integers (Steele, Lea and Flood's SplitMix64)."""

    def __init__(self, seed: int, stream: int = 0):
        self.state = (int(seed) << 32 ^ int(stream) * _GOLDEN) & _MASK

    def next(self) -> int:
        self.state = (self.state + _GOLDEN) & _MASK
        z = self.state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
        return z ^ (z >> 31)

    def below(self, n: int) -> int:
        """An integer in [0, n) (modulo reduction: a bias below n / 2^64)."""
        return self.next() % int(n)


def keep_count(n: int, fraction: float) -> int:
    """Neighbours kept of ``n`` when ``fraction`` is dropped: max(1, round(n (1 - fraction))), Python rounding."""
    return max(1, int(round(n * (1.0 - fraction))))


class Dropout:
    """One robot's dropout: ``keep(ids)`` is the subset of ``ids`` its next step reads."""

    def __init__(self, seed: int, robot_id: int):
        self.stream = SplitMix64(seed, robot_id)

    def keep(self, ids: Sequence[int]) -> tuple[int, ...]:
        """A random subset of ``ids`` (in increasing order) of size ``keep_count``; empty for no ids."""
        pool = list(ids)
        if not pool:
            return ()
        k = keep_count(len(pool), DROP_FRACTIONS[self.stream.below(len(DROP_FRACTIONS))])
        for i in range(k):  # partial Fisher-Yates shuffle
            j = i + self.stream.below(len(pool) - i)
            pool[i], pool[j] = pool[j], pool[i]
        return tuple(sorted(pool[:k]))
