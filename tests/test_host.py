"""The protocol host: timers in local time (set, re-set, cancel, dropped by a crash), clock offset and
drift, restart with and without state, and one rule for malformed or unknown actions in the simulator,
the harness and the conformance driver alike."""

from __future__ import annotations

import numpy as np
import pytest

import syncsbc
from syncsbc.host import HeapScheduler, ProtocolError, ProtocolHost, RobotClock, SimPyScheduler
from syncsbc.protocols.base import (
    Broadcast,
    CancelTimer,
    InternalBeliefChanged,
    Message,
    Protocol,
    ProtocolView,
    SetTimer,
    SyncBeliefChanged,
)
from syncsbc.testing import Harness, complete
from syncsbc.testing.driver import run_schedule

M = 3


class Scripted(Protocol):
    """Answers each event with the actions queued for it; records what it saw (local time, event)."""

    def __init__(self, robot_id: int, n_classes: int = M, **params):
        super().__init__(robot_id, n_classes)
        self.seen: list[tuple[float, object]] = []
        self.queue: list[list] = []

    def handle(self, now, event):
        self.seen.append((now, event))
        return self.queue.pop(0) if self.queue else []

    def on_prediction(self, now, p):
        return []

    def view(self) -> ProtocolView:
        z = np.zeros(self.n_classes)
        return ProtocolView(z, z, z, z)


def hosted(clock=RobotClock(), factory=None):
    sched = HeapScheduler()
    proto = Scripted(0)
    sent: list[Message] = []
    return sched, proto, sent, ProtocolHost(proto, scheduler=sched, broadcast=sent.append, clock=clock, factory=factory)


def fired(proto: Scripted) -> list[tuple[float, str]]:
    return [(t, e.name) for t, e in proto.seen if type(e).__name__ == "TimerFired"]


def test_timers_set_reset_cancel_and_fire_in_order():
    sched, proto, _, host = hosted()
    proto.queue = [[SetTimer("a", 1.0), SetTimer("b", 2.0), SetTimer("c", 0.5)]]
    host.boot()
    sched.call_later(0.2, lambda: (proto.queue.append([SetTimer("a", 3.0), CancelTimer("c")]), host.predict(np.ones(M) / M)))
    sched.run(10.0)
    # "a" re-set at 0.2 s fires once, at 3.2 s, not at 1 s; "c" was cancelled
    assert fired(proto) == [(2.0, "b"), (pytest.approx(3.2), "a")]
    assert host.due_timers() == {}


def test_a_timer_due_after_a_crash_is_dropped_and_a_restart_starts_clean():
    sched, proto, _, host = hosted()
    proto.queue = [[SetTimer("a", 1.0)]]
    host.boot()
    sched.call_later(0.5, host.crash)
    sched.call_later(0.8, host.restart)
    sched.run(5.0)
    assert fired(proto) == []  # the crash dropped it, the restart (which set nothing) did not bring it back
    assert [type(e).__name__ for _, e in proto.seen] == ["Started", "Started"]


def test_events_before_boot_or_while_down_are_dropped():
    sched, proto, _, host = hosted()
    assert host.predict(np.ones(M) / M) is None
    host.boot()
    host.crash()
    assert host.predict(np.ones(M) / M) is None
    assert len(proto.seen) == 1


def test_local_time_under_offset_and_drift():
    clock = RobotClock(offset_s=0.5, drift_ppm=2000.0)
    sched, proto, _, host = hosted(clock)
    sched.call_later(10.0, host.boot)
    proto.queue = [[SetTimer("t", 4.0)]]
    sched.run(100.0)
    (t0, _), (t1, _) = proto.seen
    assert t0 == pytest.approx(0.5 + 1.002 * 10.0)
    assert t1 - t0 == pytest.approx(4.0)  # the protocol's 4 local seconds...
    assert clock.global_time(t1) == pytest.approx(10.0 + 4.0 / 1.002)  # ...are fewer global ones on a fast clock
    assert clock.global_time(clock.local_time(7.25)) == pytest.approx(7.25)


def test_restart_keeps_the_instance_or_builds_a_fresh_one():
    made = []

    def factory(robot):
        made.append(Scripted(robot))
        return made[-1]

    _, proto, _, host = hosted(factory=factory)
    host.boot()
    host.crash()
    host.restart(keep_state=True)
    assert host.protocol is proto and len(proto.seen) == 2
    host.crash()
    host.restart(keep_state=False)
    assert host.protocol is made[0] and len(made[0].seen) == 1


def test_broadcasts_go_to_the_port_and_belief_hooks_see_changes():
    sched = HeapScheduler()
    proto = Scripted(0)
    sent, beliefs, views = [], [], []
    host = ProtocolHost(proto, scheduler=sched, broadcast=sent.append,
                        on_internal=lambda r, t, b: beliefs.append(("b", r, b)),
                        on_sync=lambda r, t, s: beliefs.append(("s", r, s)),
                        on_view=lambda r, t, v: views.append(r))
    one = (False, True, False)
    proto.queue = [[Broadcast(Message(0)), InternalBeliefChanged(one), SyncBeliefChanged(one)]]
    host.boot()
    assert sent == [Message(0)]
    assert beliefs == [("b", 0, one), ("s", 0, one)]
    assert views == [0]  # once per event that changed a belief


def test_simpy_scheduler_fires_at_inclusive_until():
    import simpy

    env = simpy.Environment()
    sched = SimPyScheduler(env)
    hits = []
    sched.call_later(2.0, lambda: hits.append(env.now))
    sched.run(2.0)
    assert hits == [2.0]


# ------------------------------------------------------------------ one rule in every place


class Junk(Scripted):
    """Started is answered with the action named by the ``bad`` parameter."""

    BAD = {
        "unknown": object(),
        "negative-delay": SetTimer("t", -1.0),
        "nameless-timer": SetTimer("", 1.0),
        "two-beliefs": InternalBeliefChanged((True, True, False)),
        "not-a-message": Broadcast("hello"),
    }

    def __init__(self, robot_id: int, n_classes: int = M, bad: str = "unknown", **params):
        super().__init__(robot_id, n_classes)
        self.queue = [[Junk.BAD[bad]]]


def _in_harness(bad):
    Harness([Junk(i, M, bad=bad) for i in range(2)], complete(2)).run(1.0)


def _in_driver(bad):
    failure = run_schedule(lambda i: Junk(i, M, bad=bad), 2, M, [("tick", 1.0)])
    assert failure is not None and failure.check == "well-formed"
    raise ProtocolError(failure.robot, 0.0, None, failure.message)


def _in_simulator(bad):
    sc = syncsbc.load_scenario(
        "scenarios/examples/esb-oracle-aggregation.yaml",
        overrides=["robots.count=2", "duration_s=1", "control.boot_jitter_s=0", "output.tof_stream=false",
                   "protocol={stack: 'test_host:Junk', params: {bad: " + bad + "}}"],
    )
    syncsbc.simulate(sc)


@pytest.mark.parametrize("bad", sorted(Junk.BAD))
def test_one_rule_for_malformed_actions_in_simulator_harness_and_driver(bad):
    reasons = {}
    for where, run in (("simulator", _in_simulator), ("harness", _in_harness), ("driver", _in_driver)):
        with pytest.raises(ProtocolError) as err:
            run(bad)
        assert err.value.robot == 0, where
        reasons[where] = err.value.reason
    assert len(set(reasons.values())) == 1, reasons


def test_a_protocol_error_names_robot_local_time_and_event():
    _, _, _, host = hosted()
    host.protocol.queue = [[SetTimer("t", float("nan"))]]
    with pytest.raises(ProtocolError, match=r"^robot 0 at local t=0 s handling Started: SetTimer 't' with delay nan$"):
        host.boot()


def test_harness_over_the_radio_medium_crashes_and_restarts_robots_from_the_fault_timeline():
    from syncsbc.protocols import ESB
    from syncsbc.scenario.faults import FaultsConfig
    from syncsbc.scenario.network import NetworkConfig
    from syncsbc.testing import MediumNetwork, noisy_predictions

    faults = FaultsConfig.model_validate({"crashes": [{"robot": 1, "at_s": 5.0, "restart_after_s": 3.0,
                                                        "keep_state": False}]})
    radio = MediumNetwork(NetworkConfig(radius_m=2.0), [[0.3 * i, 0.0] for i in range(4)], faults=faults, seed=2)
    first = [ESB(i, M) for i in range(4)]
    h = Harness(first, radio, predictions=noisy_predictions(1, M), factory=lambda r: ESB(r, M))
    trace = h.run(30.0)
    assert h.protocols[1] is not first[1] and h.protocols[0] is first[0]
    assert not [t for t, sender, *_ in trace.sent if sender == 1 and 5.0 <= t < 8.0]
    assert [t for t, sender, *_ in trace.sent if sender == 1 and t >= 8.0]
    assert trace.delivered == sum(1 for row in radio.journal.rows() if row[1] == "deliver")
    assert sorted(set(trace.final("s"))) == [(False, True, False)]
