"""Array implementations of the Sample-and-Hold stacks' Stage 1 (EWMA, neighbour table, event trigger,
hysteresis) for all robots of a run: ``bank`` (the struct of arrays and its per-robot views) and
``stacks`` (SampleHold, PureSH, ESB, ESI on it). Equal to the per-robot classes event for event."""

from .bank import StackBank, bank_bytes
from .stacks import VECTOR_STACKS, VectorESB, VectorESI, VectorPureSH, VectorSampleHold, vector_factory

__all__ = ["StackBank", "bank_bytes", "VECTOR_STACKS", "VectorESB", "VectorESI", "VectorPureSH",
           "VectorSampleHold", "vector_factory"]
