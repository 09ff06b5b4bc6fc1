"""One run of a scenario, assembled: the kernel, and the on-board part when the scenario runs a protocol.

``simulate(scenario)`` is the public entry point (also ``syncsbc.simulate``). :class:`Simulation` builds
the kernel (:mod:`syncsbc.sim.kernel`: physics, sensing, time) and, unless ``protocol.stack`` is
'none', the on-board pipeline wired to it (:func:`.build.build_onboard`: classifier, protocol stacks,
fault timeline, radio medium). After the kernel's run it adds the on-board part's files and summary
blocks (:func:`.results.add_onboard_results`).

Given the run directory (``out_dir``), a run whose rows would be large (:func:`.stream.should_stream`, or
``stream=True``) streams robots.csv, tof.npz, messages.csv and beliefs.csv there as it goes
(:mod:`.stream`; the journal and the belief log keep none of their rows, the journal's are tallied for
the summary as they are written); its result's ``write`` to the same directory then adds the other files.
"""

from __future__ import annotations

import time
from pathlib import Path

from ..core.classes import CLASSES
from ..learn.card import check_scenario
from ..measure.messages import MessageTally
from ..measure.summary import WallBlock
from ..net.journal import MessageJournal
from ..scenario import Scenario
from ..sim.kernel import Kernel, ProgressFn
from ..sim.result import RunResult
from .beliefs import BeliefLog
from .build import build_onboard, runs_protocol
from .onboard import Onboard
from .results import add_onboard_results
from .stream import RunStream, should_stream


class Simulation:
    """One run of ``scenario``. Build it, then call :meth:`run` once.

    ``kernel`` is the physical part; ``onboard`` the classifier, protocol stacks and radio of all robots,
    or None when the scenario runs no protocol (physics only).
    """

    def __init__(self, scenario: Scenario, out_dir: str | Path | None = None, stream: bool | None = None):
        started = time.perf_counter()
        self.scenario = scenario
        self.kernel = Kernel(scenario)
        protocol = runs_protocol(scenario)
        #: the run-directory stream of robots.csv and tof.npz, or None when rows are held in memory
        self.stream: RunStream | None = None
        #: the streamed journal's rows, counted as they are written (None when the journal holds them)
        self.tally: MessageTally | None = None
        journal = log = None
        if out_dir is not None and should_stream(scenario, stream):
            radius = scenario.network.radius_m if protocol else None
            self.stream = RunStream(out_dir, self.kernel.n, tof=scenario.output.tof_stream, radius_m=radius)
            self.kernel.recorder.sink = self.stream
            if protocol:  # a physics-only run has no journal or beliefs, so no messages.csv or beliefs.csv
                self.tally = MessageTally()
                journal = MessageJournal(stream=Path(out_dir) / "messages.csv", keep=False, on_chunk=self.tally.add)
                log = BeliefLog(self.kernel.n, len(CLASSES), stream=Path(out_dir) / "beliefs.csv", classes=CLASSES)
        self.onboard: Onboard | None = build_onboard(scenario, self.kernel, journal, log=log) if protocol else None
        self._startup_s = time.perf_counter() - started

    def run(self, progress: ProgressFn | None = None) -> RunResult:
        """Simulate ``duration_s`` seconds and return the result (nothing is written to disk).
        ``progress(now_s, duration_s)`` is called about once per simulated second."""
        self.start(progress)
        self.kernel.advance(self.kernel.end_s)
        return self.finish()

    def start(self, progress: ProgressFn | None = None) -> None:
        """Begin the run; then ``kernel.advance(t)`` up to ``kernel.end_s`` and :meth:`finish` (what
        :meth:`run` does in one go; a lockstep sweep steps several simulations in turn this way)."""
        if self.onboard is not None:
            self.onboard.start()  # boots and crashes go on the heap before the first tick
        self.kernel.start(progress)

    def finish(self) -> RunResult:
        """The result of a run advanced to its end: the kernel's, with the on-board files and blocks."""
        result = self.kernel.finish()
        ended = time.perf_counter()
        groups = None
        if self.stream is not None:
            result.streamed.update(self.stream.close())
            groups = self.stream.group_series()
        if self.onboard is not None:
            add_onboard_results(result, self.onboard, self.scenario, groups, self.tally)
            result.summary.out_of_distribution = check_scenario(self.scenario)[1] or None
        loop_s = result.summary.wall_time_s or 0.0
        result.summary.wall_s = WallBlock(startup_s=round(self._startup_s, 6), loop_s=loop_s,
                                          end_s=round(time.perf_counter() - ended, 6))
        return result


def simulate(
    scenario: Scenario, progress: ProgressFn | None = None, out_dir: str | Path | None = None, stream: bool | None = None
) -> RunResult:
    """Run ``scenario`` and return its :class:`RunResult` (write it with ``result.write(dir)``). With
    ``out_dir`` (the directory it will be written to), a large run streams its rows there as it goes
    (``stream``: True or False to choose; None: when they would exceed ``stream.AUTO_STREAM_BYTES``)."""
    return Simulation(scenario, out_dir, stream).run(progress)


__all__ = ["Simulation", "simulate"]
