"""Array implementations of the built-in stacks' Stage 1 (EWMA, neighbour table, event trigger or
periodic rule, hysteresis) for all robots of a run: ``bank`` (the struct of arrays and its per-robot
views), ``periodic`` (the averaging, entropy-fusion and neighbour-variance rules on it), ``stacks``
(our SampleHold, PureSH, ESB, ESI, Averaging, EntropyFusion, NeighbourVariance on it), ``authors``
(the authors' rule set on it) and ``factory`` (``vector_factory``: which twin a scenario's stack runs
on). Equal to the per-robot classes event for event."""

from .authors import (AUTHORS_VECTOR_STACKS, VectorAuthorsAveraging, VectorAuthorsEntropy, VectorAuthorsESB,
                      VectorAuthorsESI, VectorAuthorsPureSH, VectorAuthorsSampleAndHold, VectorAuthorsVariance)
from .bank import StackBank, bank_bytes
from .factory import TWINS, vector_factory
from .stacks import (VECTOR_STACKS, VectorAveraging, VectorEntropyFusion, VectorESB, VectorESI,
                     VectorNeighbourVariance, VectorPureSH, VectorSampleHold)

__all__ = ["StackBank", "bank_bytes", "VECTOR_STACKS", "AUTHORS_VECTOR_STACKS", "TWINS", "VectorAveraging",
           "VectorEntropyFusion", "VectorESB", "VectorESI", "VectorNeighbourVariance", "VectorPureSH",
           "VectorSampleHold", "VectorAuthorsAveraging", "VectorAuthorsEntropy", "VectorAuthorsESB",
           "VectorAuthorsESI", "VectorAuthorsPureSH", "VectorAuthorsSampleAndHold", "VectorAuthorsVariance",
           "vector_factory"]
