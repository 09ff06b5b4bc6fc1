"""The stacks end to end in the in-memory harness: ESB and ESI agree tightly, PureSH does not; the
stacks' own invariants (s set only when its conditions hold, ...) hold under loss, delay, duplication
and a partition; anomaly likelihood; restarts; make_stack."""

import numpy as np
import pytest

from syncsbc.protocols import (
    ESB,
    ESI,
    InternalBeliefChanged,
    PredictionReady,
    PureSH,
    Stack,
    Started,
    SyncBeliefChanged,
    TimerFired,
    make_stack,
)
from syncsbc.protocols.registry import STACKS
from syncsbc.testing import Harness, ScriptedGraph, StaticGraph, complete, noisy_predictions, ring

M = 3


def staggered(seed: int):
    """Robot i starts to see class 1 at 2 i seconds (before: no class favoured): t_GT = 14 s for 8 robots."""
    return noisy_predictions(lambda r, t: 1 if t >= 2 * r else None, M, seed=seed)


def run(cls, graph, seed=0, **net):
    harness = Harness([cls(i, M) for i in range(graph.n)], graph, predictions=staggered(seed), seed=seed, **net)
    return harness.run(60.0).sync_metrics(14.0, 1)


@pytest.mark.parametrize("net", [{}, {"loss": 0.05, "jitter_s": 0.05}], ids=["ideal", "lossy"])
def test_esb_and_esi_synchronize_pure_sh_diverges(net):
    esb, esi, pure = (run(cls, complete(8), **net) for cls in (ESB, ESI, PureSH))
    for m in (esb, esi, pure):
        assert m.concluded == 8 and m.wrong_sync == 0
    assert esb.delta_s < 1.0 and esi.delta_s < 1.0
    assert pure.delta_s > 5.0  # s = b: each robot concludes when its own evidence does
    total = {name: sum(m.messages_total.values()) for name, m in [("esb", esb), ("esi", esi), ("pure", pure)]}
    assert total["esi"] < total["pure"] < total["esb"]


def invariant_observer(failures):
    def observe(robot, now, event, actions, before, after):
        proto = observe.protocols[robot]
        for inv in type(proto).INVARIANTS:
            reason = inv(proto, now, before, after, event, actions)
            if reason:
                failures.append((robot, now, inv.__name__, reason))

    return observe


@pytest.mark.parametrize("cls", [ESB, ESI, PureSH])
def test_own_invariants_hold_under_loss_delay_duplicates_and_a_partition(cls):
    n = 6
    split = StaticGraph(n, [(0, 1), (1, 2), (3, 4), (4, 5)])
    graph = ScriptedGraph(((0.0, complete(n)), (15.0, split), (30.0, ring(n))))
    failures = []
    observer = invariant_observer(failures)
    robots = [cls(i, M) for i in range(n)]
    observer.protocols = robots
    truth = lambda r, t: 0 if t < 20 else 2  # noqa: E731 - a behavior switch at 20 s
    Harness(
        robots, graph, predictions=noisy_predictions(truth, M, seed=3), loss=0.1, delay_s=0.02, jitter_s=0.1,
        duplicate=0.1, seed=3, start_s=[0.0, 0.1, 0.2, 0.3, 0.4, 0.5], observer=observer,
    ).run(60.0)
    assert failures == []
    assert all(r.view().s[2] for r in robots)  # the swarm followed the switch


def test_invariants_catch_a_stack_that_concludes_early():
    class Hasty(ESB):
        def _on_step(self, now):
            return super()._on_step(now) + self._set_s(self.b)

    failures = []
    observer = invariant_observer(failures)
    robots = [Hasty(i, M) for i in range(4)]
    observer.protocols = robots
    Harness(robots, complete(4), predictions=noisy_predictions(1, M), observer=observer).run(30.0)
    assert {name for *_, name, _ in failures} >= {"esb_sync_only_when_quiet"}


@pytest.mark.parametrize("cls", [ESB, ESI])
def test_anomaly_rises_for_the_robot_that_disagrees(cls):
    odd = lambda r, t: 0 if r == 0 else 1  # noqa: E731 - robot 0 sees another behavior
    robots = [cls(i, M) for i in range(6)]
    Harness(robots, complete(6), predictions=noisy_predictions(odd, M, seed=1)).run(60.0)
    anomaly = [r.view().anomaly for r in robots]
    assert anomaly[0] > 0.5
    assert max(anomaly[1:]) < 0.5
    assert all(0.0 <= a <= 1.0 for a in anomaly)


@pytest.mark.parametrize("name", sorted(STACKS))
def test_restart_reports_lost_beliefs_and_starts_fresh(name):
    quick = {"gossip": {"quiet_s": 0.0, "min_neighbours": 0}, "ibs": {"min_neighbours": 0}}
    reads = STACKS[name].COMPONENTS
    config = {"stack": name, "belief": {"hyst": 1}, "smoothing": {"init": "first"}}
    robot = make_stack({**config, **{c: v for c, v in quick.items() if c in reads}}, 0, M)
    robot.handle(0.0, Started())
    robot.handle(0.1, PredictionReady(np.array([0.9, 0.05, 0.05])))
    robot.handle(0.5, TimerFired("step"))
    assert robot.view().b[0]
    actions = robot.handle(1.0, Started())
    assert InternalBeliefChanged((False,) * M) in actions
    if robot.SYNCHRONIZES and name == "pure_sh":
        assert SyncBeliefChanged((False,) * M) in actions
    view = robot.view()
    assert not view.b.any() and not view.s.any() and view.extra["predictions"] == 0


def test_make_stack_from_dicts_configs_and_references(tmp_path, monkeypatch):
    from syncsbc.scenario import scenario_from_dict

    esi = make_stack({"stack": "ESI", "trigger": {"sigma": 0.0}}, 2, M)
    assert isinstance(esi, ESI) and esi.robot_id == 2 and esi.params.trigger.sigma == 0.0
    section = scenario_from_dict({"protocol": {"stack": "pure-sh", "belief": {"hyst": 2}}}).protocol
    pure = make_stack(section, 0, M)
    assert isinstance(pure, PureSH) and pure.params.belief.hyst == 2
    assert isinstance(make_stack({}, 0, M), ESB)
    with pytest.raises(TypeError, match="trigger.sgma"):
        make_stack({"stack": "esb", "trigger": {"sgma": 1}}, 0, M)
    with pytest.raises(TypeError, match="stack esb does not read ibs"):
        make_stack({"stack": "esb", "ibs": {"quiet_s": 1.0}}, 0, M)
    with pytest.raises(TypeError, match="does not read sigma"):  # parameters sit in their component
        make_stack({"stack": "esb", "sigma": 0.0}, 0, M)
    with pytest.raises(LookupError):
        make_stack({"stack": "nope"}, 0, M)
    with pytest.raises(ValueError, match="hyst must be >= 1"):
        make_stack({"stack": "esb", "belief": {"hyst": 0}}, 0, M)
    (tmp_path / "my_protocols.py").write_text(
        "from syncsbc.protocols import ESB, Protocol, ProtocolView\n"
        "import numpy as np\n"
        "class Quiet(Protocol):\n"
        "    def __init__(self, robot_id, n_classes, level=0.0):\n"
        "        super().__init__(robot_id, n_classes); self.level = level\n"
        "    def on_prediction(self, now, p): return []\n"
        "    def view(self):\n"
        "        z = np.zeros(self.n_classes); return ProtocolView(z, z, z.astype(bool), z.astype(bool), self.level)\n"
        "class SlowESB(ESB):\n"
        "    pass\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    quiet = make_stack({"stack": "my_protocols:Quiet", "params": {"level": 0.5}}, 1, M)
    assert quiet.view().anomaly == 0.5
    slow = make_stack({"stack": "my_protocols:SlowESB", "gossip": {"quiet_s": 5.0}}, 1, M)
    assert isinstance(slow, Stack) and slow.params.gossip.quiet_s == 5.0
    also = make_stack({"stack": "my_protocols:SlowESB", "params": {"gossip": {"quiet_s": 4.0}}}, 1, M)
    assert also.params.gossip.quiet_s == 4.0


def test_harness_docstring_example_runs():
    import doctest

    import syncsbc.testing.harness as harness

    assert doctest.testmod(harness).failed == 0
