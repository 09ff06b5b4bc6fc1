"""The recorded run a live run replays: the simulator's run of the scenario, with its classifier output.

Live mode runs no physics and no classifier. ``syncsbc.live.record.record`` simulates the scenario
once (as ``syncsbc run`` does) and keeps what the robots' classifier produced: every prediction, with
its robot and the time of its window's last sample, in ``predictions.csv`` (``time_s, robot,
p_<class>...``) beside the ordinary run directory. :class:`Recording` reads such a directory back:
the predictions, the position trace (robots.csv) and the summary (segments, t_GT) the live run's
summary reuses. This module imports no simulator (robot processes read recordings).
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from ..core.classes import CLASSES
from ..errors import UserError
from ..measure.summary import Summary

PREDICTIONS = "predictions.csv"


def predictions_csv(rows: np.ndarray, classes: tuple[str, ...] = CLASSES) -> bytes:
    """predictions.csv: time (s), robot, one probability per class; rows in the order they were made."""
    buf = io.StringIO()
    buf.write(",".join(["time_s", "robot", *(f"p_{c}" for c in classes)]) + "\n")
    if len(rows):
        np.savetxt(buf, rows, fmt=["%.17g", "%d"] + ["%.9g"] * len(classes), delimiter=",")
    return buf.getvalue().encode("utf-8")


@dataclass
class Recording:
    """A run directory written by ``syncsbc.live.record.record``."""

    path: Path

    def __post_init__(self) -> None:
        self.path = Path(self.path)
        for name in ("summary.json", "robots.csv", PREDICTIONS, "scenario.yaml"):
            if not (self.path / name).is_file():
                raise UserError(f"not a live recording: {name} is missing (make one with 'syncsbc live SCENARIO')",
                                source=str(self.path))

    @cached_property
    def summary(self) -> Summary:
        import json

        return Summary.from_json(json.loads((self.path / "summary.json").read_text(encoding="utf-8")),
                                 source=str(self.path / "summary.json"))

    @cached_property
    def predictions(self) -> np.ndarray:
        """(k, 2 + M) rows: time s, robot, probabilities."""
        data = np.loadtxt(self.path / PREDICTIONS, delimiter=",", skiprows=1, ndmin=2)
        return data.reshape(-1, 2 + len(CLASSES))

    def predictions_of(self, robot: int) -> tuple[np.ndarray, np.ndarray]:
        """Robot ``robot``'s (times s, (k, M) probabilities), in time order."""
        rows = self.predictions[self.predictions[:, 1] == robot]
        order = np.argsort(rows[:, 0], kind="stable")
        return rows[order, 0], rows[order, 2:]

    @cached_property
    def robots(self) -> np.ndarray:
        """robots.csv's rows (time s, robot, x m, y m, ...)."""
        return np.loadtxt(self.path / "robots.csv", delimiter=",", skiprows=1, ndmin=2)
