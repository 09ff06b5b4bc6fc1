"""Named, independent random streams derived from one root seed.

Every component asks for its own stream by name (and index, for per-robot streams), so adding a
component or a robot never shifts the numbers another component draws. The global numpy and
``random`` generators are never touched.
"""

from __future__ import annotations

import zlib

import numpy as np


def _name_key(name: str) -> int:
    return zlib.crc32(name.encode("utf-8"))


class RandomStreams:
    """A family of ``numpy.random.Generator`` streams, one per (name, index) pair.

    >>> streams = RandomStreams(7)
    >>> a = streams.generator("placement")
    >>> b = streams.generator("sensor_noise", 3)
    """

    def __init__(self, root_seed: int):
        if root_seed < 0:
            raise ValueError("root seed must be non-negative")
        self.root_seed = int(root_seed)

    def seed_sequence(self, name: str, *index: int) -> np.random.SeedSequence:
        return np.random.SeedSequence(entropy=self.root_seed, spawn_key=(_name_key(name), *map(int, index)))

    def generator(self, name: str, *index: int) -> np.random.Generator:
        return np.random.Generator(np.random.PCG64(self.seed_sequence(name, *index)))
