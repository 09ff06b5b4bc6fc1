"""Build the on-board part of a run and wire it to the kernel.

:func:`build_onboard` makes everything the robots carry or share above the physics: the window
classifier (stream ``classifier``), one protocol stack per robot, the fault timeline (streams
``faults.*``), the message journal and the radio medium (streams ``net.*``), the belief log and the
boot times (stream ``boot``). It hands them to :class:`~.onboard.Onboard` as ports, together with the
kernel's views it needs: the SimPy environment, robot positions (for the medium), the ground truth
(for the oracle classifier), the behavior schedule's switch callback and the kernel's ``halted``
mask; and it registers the Onboard as a listener of the kernel's sensor reads.

Stacks: a built-in stack (sample_hold, pure_sh, esb, esi, averaging, entropy, variance; our rules or
the authors') runs on one array-backed ``StackBank`` for all robots (``syncsbc.protocols.vector``: the
same rules, bit-equal, fewer Python calls per step); any other stack (a ``module:Class``), or a bank
over ``MAX_BANK_BYTES``, runs the per-robot classes. ``stacks="per-robot"`` (or the
environment variable ``SYNCSBC_STACKS=per-robot``) forces the per-robot classes, for debugging.
"""

from __future__ import annotations

import os
from typing import Any, Callable

import numpy as np

from ..core.classes import CLASSES
from ..learn.runtime import make_window_classifier
from ..net.faults import FaultTimeline
from ..net.journal import MessageJournal
from ..net.medium import Medium
from ..protocols.base import Message
from ..protocols.registry import make_stack
from ..protocols.vector import bank_bytes, vector_factory
from ..scenario import Scenario
from ..sim.kernel import Kernel
from .beliefs import BeliefLog
from .onboard import Onboard


#: Environment variable choosing the simulator's stacks: "auto" (the default) or "per-robot".
STACKS_ENV = "SYNCSBC_STACKS"
STACK_MODES = ("auto", "per-robot")
#: The largest bank of array-backed stacks the simulator allocates, bytes (about 8 M N^2: 3300 robots at M = 3).
MAX_BANK_BYTES = 256 * 2**20


def stack_factory(protocol, n_robots: int, n_classes: int, stacks: str | None = None) -> Callable[[int], Any]:
    """``factory(robot)`` building each robot's stack of ``protocol`` (a scenario's section): on one
    shared ``StackBank`` where ``stacks`` (default: ``$SYNCSBC_STACKS`` or "auto") allows it and the
    stack has a bank-backed twin, else per robot (``make_stack``). The factory's ``bank`` is the bank or None."""
    mode = stacks if stacks is not None else os.environ.get(STACKS_ENV, "auto")
    if mode not in STACK_MODES:
        raise ValueError(f"stacks must be one of {', '.join(STACK_MODES)}, got {mode!r}")
    if mode == "auto" and bank_bytes(n_robots, n_classes) <= MAX_BANK_BYTES:
        factory = vector_factory(protocol, n_robots, n_classes)
        if factory is not None:
            return factory

    def per_robot(robot: int):
        return make_stack(protocol, robot, n_classes)

    per_robot.bank = None  # type: ignore[attr-defined]
    return per_robot


def runs_protocol(scenario: Scenario) -> bool:
    """Whether the scenario runs on-board protocol stacks (``protocol.stack`` other than 'none')."""
    protocol = getattr(scenario, "protocol", None)
    return protocol is not None and str(protocol.stack).lower() != "none"


def truth_port(kernel: Kernel, classes: tuple[str, ...]) -> Callable[[np.ndarray], np.ndarray]:
    """The oracle's input: fn(robots) -> each robot's true class index (into ``classes``) while the
    current segment's swarm shows its behavior (converged, or inside its bands), else -1."""
    index = {c: i for i, c in enumerate(classes)}

    def truth(robots: np.ndarray) -> np.ndarray:
        if not kernel.in_behavior:
            return np.full(len(robots), -1, dtype=np.int64)
        ctrls = kernel.schedule.controllers(kernel.env.now)
        return np.array([index.get(ctrls[r].behavior, -1) for r in robots.tolist()], dtype=np.int64)

    return truth


def build_onboard(scenario: Scenario, kernel: Kernel, journal: MessageJournal | None = None,
                  stacks: str | None = None, log: BeliefLog | None = None) -> Onboard:
    """The classifier, protocol stacks, fault timeline and radio of all robots of ``kernel``'s run,
    attached to it (its sensor reads feed the classifier, a crash halts the robot's motors). ``journal``:
    the medium's message journal (a streaming one); a new in-memory one by default. ``stacks``: "auto"
    or "per-robot" (:func:`stack_factory`). ``log``: the belief log (a streaming one, for the classes
    ``CLASSES``); a new in-memory one by default."""
    sc = scenario
    n = kernel.n
    streams = kernel.streams
    if sc.classifier.model != "oracle":
        # In-simulation batches are small (the windows due in one tick); torch's intra-op thread pool
        # then costs far more than it saves (measured 600 ms vs 7.5 ms per window on 2 shared cores).
        import torch

        torch.set_num_threads(1)
    classifier = make_window_classifier(sc.classifier, n, sc.sensor.rate_hz, streams.generator("classifier"))
    m = len(CLASSES)

    new_stack = stack_factory(sc.protocol, n, m, stacks)
    robots = [new_stack(i) for i in range(n)]
    faults = FaultTimeline(sc.faults, n, streams)
    w, h = kernel.world.width_m, kernel.world.height_m
    walls = [((0, 0), (w, 0)), ((w, 0), (w, h)), ((w, h), (0, h)), ((0, h), (0, 0))]
    onboard: Onboard | None = None

    def deliver(receiver: int, message: Message) -> None:
        onboard.deliver(receiver, message)  # type: ignore[union-attr]  (bound below, before any delivery)

    medium = Medium(
        kernel.env, sc.network, faults, streams, n, positions=kernel.world.positions,
        deliver=deliver, journal=journal if journal is not None else MessageJournal(), obstacles=walls, body_radius_m=sc.robots.radius_m,
        snapshots=True,  # World.positions: a new array each physics step, never changed in place
    )
    jitter = sc.control.boot_jitter_s
    boots = streams.generator("boot").uniform(0.0, jitter, n) if jitter > 0 else np.zeros(n)
    onboard = Onboard(
        env=kernel.env,
        classes=CLASSES,
        classifier=classifier,
        stacks=robots,
        new_stack=new_stack,
        medium=medium,
        faults=faults,
        log=log if log is not None else BeliefLog(n, m),
        truth=truth_port(kernel, CLASSES),
        on_sync=kernel.schedule.on_sync_belief,
        halted=kernel.halted,
        boot_times_s=boots,
    )
    kernel.tof_listeners.append(onboard.on_tof)
    return onboard
