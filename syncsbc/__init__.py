"""syncsbc: decentralized swarm behavior classification and synchronized consensus, simulated.

Python API::

    import syncsbc
    scenario = syncsbc.load_scenario("scenarios/examples/aggregation-a1.yaml", overrides=["duration_s=30"])
    result = syncsbc.simulate(scenario)
    result.write("runs/a1")
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .core.version import __version__
from .scenario import Scenario, load_scenario

if TYPE_CHECKING:  # pragma: no cover
    from .pipeline.simulation import Simulation, simulate
    from .sim.result import RunResult


def __getattr__(name: str):
    # The pipeline pulls in the kernel (pymunk, simpy) and the on-board part; import it only when asked for.
    if name in {"simulate", "Simulation"}:
        from .pipeline import simulation

        return getattr(simulation, name)
    if name == "RunResult":
        from .sim.result import RunResult

        return RunResult
    if name in {"RunDir", "sweep_frame"}:
        from .report import frames

        return getattr(frames, name)
    raise AttributeError(f"module 'syncsbc' has no attribute {name!r}")


__all__ = ["Scenario", "load_scenario", "simulate", "Simulation", "RunResult", "RunDir", "sweep_frame", "__version__"]
