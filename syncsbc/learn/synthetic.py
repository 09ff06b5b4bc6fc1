"""Seeded synthetic ToF streams, one shape per class, for tests and benchmarks (not simulator data).

aggregation: a near, slowly drifting distance; cyclic_pursuit: a sinusoid; dispersal: piecewise-constant
steps at wall-like distances. Every stream gets Gaussian noise. All values are metres.
"""

from __future__ import annotations

import numpy as np

from ..core.classes import CLASSES
from .dataset import Dataset, from_streams


def synthetic_stream(label: int, n: int, rate_hz: float, rng: np.random.Generator) -> np.ndarray:
    """One stream of ``n`` samples at ``rate_hz`` for class index ``label``."""
    t = np.arange(n) / rate_hz
    name = CLASSES[label]
    if name == "aggregation":
        x = 0.15 + 0.05 * np.sin(2 * np.pi * rng.uniform(0.01, 0.03) * t + rng.uniform(0, 2 * np.pi))
    elif name == "cyclic_pursuit":
        x = 0.8 + 0.4 * np.sin(2 * np.pi * rng.uniform(0.1, 0.3) * t + rng.uniform(0, 2 * np.pi))
    else:
        edges = np.cumsum(rng.uniform(2.0, 5.0, size=int(t[-1] / 2.0) + 2) * rate_hz).astype(int)
        levels = rng.uniform(0.9, 1.7, size=len(edges) + 1)
        x = levels[np.searchsorted(edges, np.arange(n), side="right")]
    return (x + rng.normal(0.0, 0.02, size=n)).astype(np.float32)


def synthetic_dataset(streams_per_class: int = 4, samples: int = 400, rate_hz: float = 22.0,
                      seed: int = 0) -> Dataset:
    """A split :class:`Dataset` of ``streams_per_class`` synthetic streams of each class."""
    rng = np.random.default_rng(seed)
    streams, labels, records = [], [], []
    for k in range(len(CLASSES)):
        for j in range(streams_per_class):
            streams.append(synthetic_stream(k, samples, rate_hz, rng))
            labels.append(k)
            records.append({"episode": f"synthetic-{k}-{j}", "controller": f"S{k}", "robot": j, "seed": seed})
    return from_streams(streams, labels, sample_rate_hz=rate_hz, records=records,
                        info={"name": "synthetic", "seeds": [seed]})
