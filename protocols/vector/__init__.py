"""Array implementations of our built-in stacks' Stage 1 (EWMA, neighbour table, event trigger or
periodic rule, hysteresis) for all robots of a run: ``bank`` (the struct of arrays and its per-robot
views), ``periodic`` (the averaging, entropy-fusion and neighbour-variance rules on it) and ``stacks``
(SampleHold, PureSH, ESB, ESI, Averaging, EntropyFusion, NeighbourVariance on it). Equal to the
per-robot classes event for event."""

from .bank import StackBank, bank_bytes
from .stacks import (VECTOR_STACKS, VectorAveraging, VectorEntropyFusion, VectorESB, VectorESI,
                     VectorNeighbourVariance, VectorPureSH, VectorSampleHold, vector_factory)

__all__ = ["StackBank", "bank_bytes", "VECTOR_STACKS", "VectorAveraging", "VectorEntropyFusion", "VectorESB",
           "VectorESI", "VectorNeighbourVariance", "VectorPureSH", "VectorSampleHold", "vector_factory"]
