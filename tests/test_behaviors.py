"""Each known controller, 8 robots, 120 s from the authors' grid, 3 seeds, shows its behavior.

Signatures, measured on the mean over the last 30 s (t >= 90 s). Scatter is normalised by r^2 with
r half the arena diagonal, so positions spread uniformly at random over the arena give
(w^2 + h^2) / 12 / r^2 = 1/3:

- aggregation ends compact: scatter < 0.05, i.e. an RMS distance to the centroid below
  sqrt(0.05) r = 0.25 m, about two body diameters around a pile of 8 robots;
- dispersal spreads out: scatter > 1/3, more spread than uniformly random positions;
- cyclic pursuit rotates steadily about the centroid: radial variance < 0.005 (a ring) and the
  tangential speed |group rotation| above half the average speed, with a constant sign (the sense
  of rotation never flips during the last 30 s).

The robot-detecting sensor semantics (``behavior.detection.targets: robots``) are the default; with
a raw ToF threshold that walls also trigger, none of the nine controllers shows its behavior in this
arena (docs/world.md has the numbers).
"""

from __future__ import annotations

import numpy as np
import pytest

import syncsbc
from syncsbc.core.controllers import KNOWN_CONTROLLERS

SEEDS = (0, 1, 2)


def _tail(result, name):
    t = result.metric("time_s")
    return result.metric(name)[t >= 90.0]


@pytest.mark.parametrize("controller", list(KNOWN_CONTROLLERS))
def test_controller_shows_its_behavior(controller):
    behavior = KNOWN_CONTROLLERS[controller].behavior
    for seed in SEEDS:
        sc = syncsbc.load_scenario(
            "scenarios/examples/aggregation-a1.yaml",
            overrides=[f"behavior.schedule.0.controller={controller}", "output.tof_stream=false"],
            seed=seed,
        )
        r = syncsbc.simulate(sc)
        scatter = _tail(r, "scatter").mean()
        rv = _tail(r, "radial_variance").mean()
        gr = _tail(r, "group_rotation")
        speed = _tail(r, "average_speed").mean()
        where = f"{controller} seed {seed}: scatter={scatter:.3f} rv={rv:.4f} gr={gr.mean():+.3f} speed={speed:.3f}"
        if behavior == "aggregation":
            assert scatter < 0.05, where
        elif behavior == "dispersal":
            assert scatter > 1 / 3, where
        else:
            assert rv < 0.005, where
            assert abs(gr.mean()) > 0.5 * speed, where
            assert np.all(np.sign(gr) == np.sign(gr.mean())), where
