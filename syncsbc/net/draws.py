"""Block-buffered random draws: numbers from one numpy Generator, handed out a few at a time.

The medium makes a handful of random decisions per broadcast; drawing them one numpy call at a time
would dominate its cost. A ``Draws`` fills a block with one vectorised call and serves Python floats
from it. The sequence served depends only on the generator, the sampler and the block size (fixed
here), so the same seed gives the same decisions.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

#: Numbers drawn per refill.
BLOCK = 4096

Sampler = Callable[[np.random.Generator, int], np.ndarray]


def uniform(rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` uniforms on [0, 1)."""
    return rng.random(n)


class Draws:
    """Floats from ``sampler(rng, BLOCK)``, served in order by ``next()`` or ``take(k)``."""

    __slots__ = ("_rng", "_sampler", "_buf", "_pos")

    def __init__(self, rng: np.random.Generator, sampler: Sampler = uniform):
        self._rng = rng
        self._sampler = sampler
        self._buf: list[float] = []
        self._pos = 0

    def _refill(self) -> None:
        rest = self._buf[self._pos :]
        self._buf = rest + self._sampler(self._rng, BLOCK).tolist()
        self._pos = 0

    def next(self) -> float:
        """The next number."""
        if self._pos >= len(self._buf):
            self._refill()
        value = self._buf[self._pos]
        self._pos += 1
        return value

    def take(self, k: int) -> list[float]:
        """The next ``k`` numbers, as a list."""
        pos = self._pos
        if pos + k > len(self._buf):
            while pos + k > len(self._buf):
                self._refill()
                pos = self._pos
        self._pos = pos + k
        return self._buf[pos : pos + k]
