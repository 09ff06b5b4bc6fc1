"""One run of a scenario, assembled: the kernel, and the on-board part when the scenario runs a protocol.

``simulate(scenario)`` is the public entry point (also ``syncsbc.simulate``). :class:`Simulation` builds
the kernel (:mod:`syncsbc.sim.kernel`: physics, sensing, time) and, unless ``protocol.stack`` is
'none', the on-board pipeline wired to it (:func:`.build.build_onboard`: classifier, protocol stacks,
fault timeline, radio medium). After the kernel's run it adds the on-board part's files and summary
blocks (:func:`.results.add_onboard_results`).
"""

from __future__ import annotations

from ..scenario import Scenario
from ..sim.kernel import Kernel, ProgressFn
from ..sim.result import RunResult
from .build import build_onboard, runs_protocol
from .onboard import Onboard
from .results import add_onboard_results


class Simulation:
    """One run of ``scenario``. Build it, then call :meth:`run` once.

    ``kernel`` is the physical part; ``onboard`` the classifier, protocol stacks and radio of all robots,
    or None when the scenario runs no protocol (physics only).
    """

    def __init__(self, scenario: Scenario):
        self.scenario = scenario
        self.kernel = Kernel(scenario)
        self.onboard: Onboard | None = build_onboard(scenario, self.kernel) if runs_protocol(scenario) else None

    def run(self, progress: ProgressFn | None = None) -> RunResult:
        """Simulate ``duration_s`` seconds and return the result (nothing is written to disk).
        ``progress(now_s, duration_s)`` is called about once per simulated second."""
        if self.onboard is not None:
            self.onboard.start()  # boots and crashes go on the heap before the first tick
        result = self.kernel.run(progress)
        if self.onboard is not None:
            add_onboard_results(result, self.onboard, self.scenario)
        return result


def simulate(scenario: Scenario, progress: ProgressFn | None = None) -> RunResult:
    """Run ``scenario`` and return its :class:`RunResult` (write it with ``result.write(dir)``)."""
    return Simulation(scenario).run(progress)


__all__ = ["Simulation", "simulate"]
