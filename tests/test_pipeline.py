"""The pipeline: the kernel alone is physics, sensing and time; Onboard runs on its ports alone."""

from __future__ import annotations

import numpy as np
import simpy

import syncsbc
from syncsbc.core.classes import CLASSES
from syncsbc.core.rng import RandomStreams
from syncsbc.learn.runtime import make_window_classifier
from syncsbc.net.faults import FaultTimeline
from syncsbc.net.journal import MessageJournal
from syncsbc.net.medium import Medium
from syncsbc.pipeline.beliefs import BeliefLog
from syncsbc.pipeline.onboard import Onboard
from syncsbc.protocols.registry import make_stack
from syncsbc.sim.kernel import Kernel

ESB = ["classifier.model=oracle", "protocol.stack=esb", "output.tof_stream=false", "duration_s=6", "robots.count=4"]


def test_the_kernel_halts_the_robots_its_halted_port_names():
    sc = syncsbc.load_scenario("scenarios/examples/dispersal-d1.yaml", overrides=["duration_s=4", "robots.count=4"])
    kernel = Kernel(sc)
    kernel.halted[1] = True
    rows = kernel.run().robots
    mine, others = rows[rows[:, 1] == 1], rows[rows[:, 1] != 1]
    assert np.all(mine[:, 5] == 0) and np.all(mine[:, 6] == 0)
    assert np.any(others[:, 5] != 0)


def test_simulation_attaches_the_onboard_part_from_outside():
    sc = syncsbc.load_scenario("scenarios/examples/aggregation-a1.yaml", overrides=ESB)
    sim = syncsbc.Simulation(sc)
    assert sim.onboard is not None
    assert sim.onboard.on_tof in sim.kernel.tof_listeners and sim.onboard.down is sim.kernel.halted
    full = sim.run()
    assert full.summary.protocol == "esb" and full.summary.messages.sent > 0
    # Without crashes or on_sync switches the on-board part never moves a robot: the kernel alone
    # gives the same trajectories, and no protocol blocks.
    alone = Kernel(sc).run()
    assert np.array_equal(alone.robots, full.robots)
    assert alone.summary.protocol is None and alone.summary.sync is None
    physics = syncsbc.Simulation(syncsbc.load_scenario("scenarios/examples/dispersal-d1.yaml"))
    assert physics.onboard is None and physics.kernel.tof_listeners == []


def test_onboard_runs_on_its_ports_without_a_kernel():
    n = 3
    sc = syncsbc.load_scenario(None, overrides=[
        f"robots.count={n}", "classifier.model=oracle", "classifier.oracle.accuracy=1", "classifier.oracle.spread=0",
        "classifier.window=44", "classifier.stride=11", "protocol.stack=esb",
        "faults.crashes=[{robot: 2, at_s: 16, restart_after_s: 2}]",
    ])
    env, streams = simpy.Environment(), RandomStreams(0)
    positions = np.array([[0.2, 0.2], [0.4, 0.2], [0.6, 0.2]])
    faults = FaultTimeline(sc.faults, n, streams)
    halted = np.zeros(n, dtype=bool)
    switches: list[tuple[int, str | None, float]] = []
    onboard: Onboard | None = None
    medium = Medium(env, sc.network, faults, streams, n, positions=lambda: positions,
                    deliver=lambda r, m: onboard.deliver(r, m), journal=MessageJournal())
    onboard = Onboard(
        env=env, classes=CLASSES,
        classifier=make_window_classifier(sc.classifier, n, sc.sensor.rate_hz, streams.generator("classifier")),
        stacks=[make_stack(sc.protocol, r, len(CLASSES)) for r in range(n)],
        new_stack=lambda r: make_stack(sc.protocol, r, len(CLASSES)),
        medium=medium, faults=faults, log=BeliefLog(n, len(CLASSES)),
        truth=lambda robots: np.zeros(len(robots), dtype=np.int64),  # every robot is aggregating
        on_sync=lambda r, behavior, t: switches.append((r, behavior, t)),
        halted=halted, boot_times_s=np.zeros(n),
    )
    onboard.start()
    seen_halted = {}

    def sensor():
        for k in range(int(20 * sc.sensor.rate_hz)):
            yield env.timeout(k / sc.sensor.rate_hz - env.now)
            onboard.on_tof(np.arange(n), np.full(n, env.now), np.full(n, 0.5))
            seen_halted[round(env.now)] = halted.copy()

    env.process(sensor())
    env.run(until=20)
    assert {r for r, behavior, _ in switches if behavior == "aggregation"} == set(range(n))
    assert onboard.log.events == [(16.0, 2, "crash"), (18.0, 2, "restart")]
    assert seen_halted[17].tolist() == [False, False, True] and not seen_halted[19].any()
    assert len(onboard.log.array()) > 0 and len(medium.journal.messages) > 0
