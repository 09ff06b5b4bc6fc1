"""The protocol conformance kit and an in-memory network harness (shipped, for your protocols too).

* ``Harness`` / ``Trace``: run N protocol instances over a static or scripted graph with seeded loss,
  delay and duplication (``GraphNetwork``), or over the simulator's radio medium (``MediumNetwork``).
* ``strategies``: hypothesis strategies (probability vectors, predictions, connected graphs, schedules).
* ``driver``: interpret a schedule of timers, deliveries, losses, duplicates and reorderings against
  a protocol class and collect violations of the generic and the protocol's own invariants.
* ``machine``: the same as a hypothesis ``RuleBasedStateMachine`` for your own test suite.
* ``checks``: the checks ``syncsbc check`` runs; ``replay``: counterexamples as JSON event lists.
"""

from .graphs import ScriptedGraph, StaticGraph, complete, empty, line, ring, star
from .harness import Harness, PredictionFn, Trace, noisy_predictions
from .network import GraphNetwork, MediumNetwork

__all__ = [
    "Harness", "Trace", "PredictionFn", "noisy_predictions", "GraphNetwork", "MediumNetwork",
    "StaticGraph", "ScriptedGraph", "complete", "empty", "line", "ring", "star",
]
