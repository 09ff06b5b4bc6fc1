"""The conformance kit: built-in stacks pass, and each generic check catches the bug it exists for,
with a replayable counterexample."""

import json

import numpy as np
import pytest
from hypothesis import find, given, settings

from syncsbc.protocols import ESB, ESI, PureSH, Protocol, ProtocolView
from syncsbc.protocols.registry import STACKS
from syncsbc.protocols.trigger import StateMessage
from syncsbc.testing.checks import check_protocol
from syncsbc.testing.machine import protocol_machine
from syncsbc.testing.replay import build, replay
from syncsbc.testing.strategies import BOOT_JITTER_S, boot_offsets

M = 3


@pytest.mark.parametrize("name", sorted(STACKS))
def test_built_in_stacks_are_valid(name):
    report = check_protocol(STACKS[name], examples=8, seed=1, agreement_examples=1)
    assert report.valid, [(r.name, r.detail) for r in report.results if not r.ok]


class _Simple(Protocol):
    """Broadcasts its prediction's argmax as a state; believes the last prediction's argmax."""

    SYNCHRONIZES = False

    def __init__(self, robot_id, n_classes):
        super().__init__(robot_id, n_classes)
        self.b = (False,) * n_classes

    def _belief(self, p):
        return tuple(i == int(np.argmax(p)) for i in range(self.n_classes))

    def on_start(self, now):
        return []

    def on_prediction(self, now, p):
        from syncsbc.protocols import Broadcast, InternalBeliefChanged

        self.b = self._belief(p)
        return [InternalBeliefChanged(self.b), Broadcast(StateMessage(self.robot_id, 1, tuple(float(x) for x in p)))]

    def view(self):
        z = np.zeros(self.n_classes)
        return ProtocolView(z, z, np.array(self.b), np.zeros(self.n_classes, bool))


class SharesState(_Simple):
    seen = []  # class-level list: every instance appends to the same one

    def on_prediction(self, now, p):
        self.seen.append(self.robot_id)
        return super().on_prediction(now, p)


class UsesGlobalRandom(_Simple):
    def view(self):
        v = super().view()
        v.P[0] = np.random.random()
        return v


class BadBelief(_Simple):
    def _belief(self, p):
        return tuple(bool(x > 0.2) for x in p)


class Undeclared(StateMessage):
    kind = "message"


class UndeclaredKind(_Simple):
    def on_prediction(self, now, p):
        from syncsbc.protocols import Broadcast

        return super().on_prediction(now, p)[:1] + [Broadcast(Undeclared(self.robot_id, 1, (0.0,) * self.n_classes))]


class NeverAgrees(_Simple):
    def _belief(self, p):
        return tuple(i == self.robot_id % self.n_classes for i in range(self.n_classes))


@pytest.mark.parametrize(
    "cls, check",
    [
        (SharesState, "isolated"),
        (UsesGlobalRandom, "deterministic"),
        (BadBelief, "well-formed"),
        (UndeclaredKind, "sizes"),
        (NeverAgrees, "agreement"),
    ],
)
def test_each_check_catches_its_bug(cls, check):
    report = check_protocol(cls, examples=30, seed=0, agreement_examples=3, horizon_s=10.0, only=[check])
    failed = {r.name: r for r in report.results if not r.ok}
    assert check in failed, [(r.name, r.detail) for r in report.results]
    doc = json.loads(json.dumps(failed[check].counterexample))  # JSON round trip
    if check != "agreement":
        proto, events = build(doc)
        assert isinstance(proto, cls) and events
        assert len(replay(doc)) == len(events)
        assert len(events) <= 12  # shrunk


def test_own_invariant_violation_is_reported():
    class Hasty(ESB):
        def _on_step(self, now):
            return super()._on_step(now) + self._set_s(self.b)

    report = check_protocol(Hasty, examples=15, seed=0, only=["invariants"])
    failed = {r.name: r for r in report.results if not r.ok}
    assert "invariants" in failed and "esb_sync_only_when_quiet" in failed["invariants"].detail


@pytest.mark.parametrize("cls", [ESB, ESI, PureSH])
def test_state_machine(cls):
    machine = protocol_machine(lambda i: cls(i, M), n_robots=3, n_classes=M)
    machine.TestCase.settings = settings(max_examples=8, stateful_step_count=40, deadline=None)
    machine.TestCase("runTest").runTest()


@given(boot_offsets(5))
def test_boot_offsets_stay_within_the_simulators_boot_jitter(start_s):
    assert len(start_s) == 5 and all(0.0 <= t <= BOOT_JITTER_S for t in start_s)


def test_boot_offsets_shrink_to_lockstep_else_to_an_even_spread():
    assert BOOT_JITTER_S == 0.5  # control.boot_jitter_s's default
    assert find(boot_offsets(4), lambda t: True) == (0.0,) * 4  # a failure in lockstep is shown in lockstep
    assert find(boot_offsets(4), lambda t: any(t)) == (0.0, 0.125, 0.25, 0.375)
    assert find(boot_offsets(4, 0.0), lambda t: True) == (0.0,) * 4


class InPhaseOnly(_Simple):
    """Believes its prediction only when it booted at t = 0: agrees in lockstep, never out of phase."""

    def on_start(self, now):
        self.in_phase = now == 0.0
        return []

    def _belief(self, p):
        return super()._belief(p) if self.in_phase else (False,) * self.n_classes


def test_agreement_boots_robots_out_of_phase_deterministically_per_seed():
    kw = dict(examples=8, agreement_examples=2, horizon_s=5.0, only=["agreement"])
    first = check_protocol(InPhaseOnly, seed=3, **kw).results[0]
    again = check_protocol(InPhaseOnly, seed=3, **kw).results[0]
    assert not first.ok and first.counterexample == again.counterexample
    assert "booting all at t = 0 the same robots do conclude" in first.detail
    assert check_protocol(InPhaseOnly, seed=3, boot_jitter_s=0.0, **kw).valid
