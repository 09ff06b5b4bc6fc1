"""Recording a scenario for live mode: one simulated run, with every prediction its classifier made.

The robots' classifier is a port of the on-board pipeline (``Onboard.classifier``); :class:`_Tap`
stands in front of it and keeps each flushed batch, so the predictions are exactly the simulated
run's. They are written as predictions.csv (:func:`~.recording.predictions_csv`) in the run directory.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.classes import CLASSES
from ..errors import UserError
from ..pipeline.simulation import Simulation
from ..scenario import Scenario
from .recording import PREDICTIONS, predictions_csv


class _Tap:
    """The robots' classifier, with every flushed prediction kept (time s, robot, probabilities)."""

    def __init__(self, classifier):
        self._inner = classifier
        self.rows: list[np.ndarray] = []

    def __getattr__(self, name):
        return getattr(self._inner, name)

    def push_many(self, *args, **kwargs):
        return self._inner.push_many(*args, **kwargs)

    def reset(self, *args, **kwargs):
        return self._inner.reset(*args, **kwargs)

    def flush(self):
        pred = self._inner.flush()
        if len(pred.robots):
            self.rows.append(np.column_stack([pred.times_s, pred.robots, np.asarray(pred.probs, dtype=float)]))
        return pred


def record(scenario: Scenario, out_dir: str | Path) -> Path:
    """Simulate ``scenario`` into the run directory ``out_dir``, plus its predictions.csv; returns the path."""
    sim = Simulation(scenario)
    if sim.onboard is None:
        raise UserError("live mode runs a protocol stack; this scenario has none", source="protocol.stack")
    tap = sim.onboard.classifier = _Tap(sim.onboard.classifier)
    result = sim.run()
    rows = np.concatenate(tap.rows) if tap.rows else np.zeros((0, 2 + len(CLASSES)))
    result.extra_files[PREDICTIONS] = predictions_csv(rows)
    return result.write(out_dir)
