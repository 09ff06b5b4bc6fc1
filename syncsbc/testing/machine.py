"""A hypothesis state machine over N instances of a protocol, for your own test suite.

    from syncsbc.testing.machine import protocol_machine
    TestMine = protocol_machine(lambda i: MyProtocol(i, 3), n_robots=3, n_classes=3).TestCase

Rules: tick (fire due timers), predict, deliver any earlier message to any robot (so losses,
duplicates and reorderings), restart. After every rule the driver's checks must hold (see
``syncsbc.testing.driver``); at teardown every robot is replayed for determinism and isolation.
"""

from __future__ import annotations

from typing import Callable

from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, invariant, rule

from syncsbc.protocols.base import Protocol

from .driver import Driver
from .strategies import probability_vectors


def protocol_machine(factory: Callable[[int], Protocol], n_robots: int = 3, n_classes: int = 3) -> type[RuleBasedStateMachine]:
    """A ``RuleBasedStateMachine`` class driving ``n_robots`` instances made by ``factory(robot_id)``."""

    class ProtocolMachine(RuleBasedStateMachine):
        def __init__(self) -> None:
            super().__init__()
            self.driver = Driver(factory, n_robots, n_classes)

        @rule(dt=st.floats(0.01, 1.5))
        def tick(self, dt: float) -> None:
            self.driver.apply(("tick", dt))

        @rule(robot=st.integers(0, n_robots - 1), p=probability_vectors(n_classes))
        def predict(self, robot: int, p) -> None:
            self.driver.apply(("predict", robot, p))

        @rule(k=st.integers(0, 12), robot=st.integers(0, n_robots - 1))
        def deliver(self, k: int, robot: int) -> None:
            self.driver.apply(("deliver", k, robot))

        @rule(robot=st.integers(0, n_robots - 1))
        def restart(self, robot: int) -> None:
            self.driver.apply(("restart", robot))

        @invariant()
        def checks_hold(self) -> None:
            f = self.driver.failure
            assert f is None, f"{f.check}: robot {f.robot}: {f.message}"

        def teardown(self) -> None:
            f = self.driver.finish()
            assert f is None, f"{f.check}: robot {f.robot}: {f.message}"

    ProtocolMachine.__name__ = ProtocolMachine.__qualname__ = "ProtocolMachine"
    return ProtocolMachine
