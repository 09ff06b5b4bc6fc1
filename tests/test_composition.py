"""Stage 1 composed into Stage 2: the worked composition (ESB's gossip over entropy fusion) is what its
components say, passes ``syncsbc check``, and concludes in a short ``syncsbc run``; the extension points
compose the other way round too (ESI over averaging, its Stage-1 value carried in its own messages)."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from syncsbc.cli import main
from syncsbc.protocols import ESB, ESI, Broadcast, MessageReceived, PredictionReady, SampleHold, Started, TimerFired
from syncsbc.protocols.belief.averaging import AverageMessage, AveragingStage1
from syncsbc.protocols.belief.entropy import EntropyMessage, EntropyParams, EntropyStage1
from syncsbc.protocols.examples.esb_entropy import EntropyESB, shares_its_strongest_choice
from syncsbc.protocols.stack import STEP
from syncsbc.protocols.stage1 import held_state_only_at_triggers
from syncsbc.protocols.sync.gossip import GossipMessage
from syncsbc.protocols.sync.ibs import IbsMessage
from syncsbc.protocols.wire import f32

ROOT = Path(__file__).resolve().parents[1]
REF = "syncsbc.protocols.examples.esb_entropy:EntropyESB"


def test_components_and_invariants_follow_the_stage1_component():
    assert list(ESB.COMPONENTS) == ["consensus", "smoothing", "trigger", "belief", "gossip", "anomaly"]
    assert list(EntropyESB.COMPONENTS) == ["consensus", "smoothing", "belief", "gossip", "anomaly"]
    assert EntropyESB.COMPONENTS["belief"] is EntropyParams
    assert held_state_only_at_triggers in ESB.INVARIANTS
    assert held_state_only_at_triggers not in EntropyESB.INVARIANTS
    assert set(ESB.SYNC_INVARIANTS) < set(EntropyESB.INVARIANTS)
    assert shares_its_strongest_choice in EntropyESB.INVARIANTS
    with pytest.raises(TypeError, match="does not read trigger"):
        EntropyESB(0, 3, trigger={"sigma": 0.0})


def _step(robot, now):
    return robot.handle(now, TimerFired(STEP))


def test_entropy_esb_shares_entropy_and_gossip_only():
    robot = EntropyESB(0, 3, belief={"on": 0.3, "hyst": 1})
    robot.handle(0.0, Started())
    robot.handle(0.1, PredictionReady(np.array([0.8, 0.1, 0.1])))
    sent = [a.message for a in _step(robot, 0.5) if isinstance(a, Broadcast)]
    assert [type(m) for m in sent] == [EntropyMessage] and sent[0].choice == 0 and sent[0].size_bytes() == 13
    assert robot.view().b.tolist() == [True, False, False]
    assert robot.view().extra["belief_changed_s"] == 0.5
    # a neighbour's entropy message is stored by Stage 1; Stage 2's timers send gossip only
    robot.handle(0.6, MessageReceived(
        EntropyMessage(sender=1, seq=1, choice=0, certainty=f32([0.9])[0])))
    assert robot.table.states(0.6)[1].tolist() == [0.0, f32([0.9])[0]]
    kinds = {type(a.message) for t in np.arange(1.0, 4.0, 0.5) for a in robot.handle(float(t), TimerFired("gossip.roll"))
             if isinstance(a, Broadcast)}
    assert kinds == {GossipMessage}


def test_esi_over_averaging_carries_stage1_in_its_own_messages():
    class AveragingESI(ESI):
        STAGE1 = AveragingStage1

    assert list(AveragingESI.COMPONENTS) == ["consensus", "smoothing", "belief", "ibs", "anomaly"]
    robot = AveragingESI(0, 3)
    robot.handle(0.0, Started())
    robot.handle(0.1, PredictionReady(np.array([0.6, 0.3, 0.1])))
    sent = [a.message for a in _step(robot, 0.5) if isinstance(a, Broadcast)]
    assert [type(m) for m in sent] == [IbsMessage] and sent[0].state == f32(robot.stage1.rule.x)
    # its own Stage-1 kind is neither sent nor read; the piggybacked value is
    robot.handle(0.6, MessageReceived(
        AverageMessage(sender=1, seq=1, x=(1.0, 0.0, 0.0))))
    assert 1 not in robot.table.states(0.6)
    robot.handle(0.7, MessageReceived(
        IbsMessage(sender=2, seq=1, state=(0.0, 1.0, 0.0), lanes=sent[0].lanes)))
    assert robot.table.states(0.7)[2].tolist() == [0.0, 1.0, 0.0]


def test_on_belief_is_where_stage2_sees_stage1():
    seen = []

    class Watching(SampleHold):
        def on_belief(self, now, b):
            seen.append((now, b))
            return super().on_belief(now, b)

    robot = Watching(0, 3, trigger={"sigma": 0.0}, belief={"hyst": 1}, smoothing={"init": "first"})
    robot.handle(0.0, Started())
    _step(robot, 0.5)
    robot.handle(0.6, PredictionReady(np.array([0.9, 0.05, 0.05])))
    _step(robot, 1.0)
    assert seen == [(0.5, None), (1.0, (True, False, False))]


def test_composition_passes_syncsbc_check(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["check", REF, "--examples", "8", "--seed", "0"])
    out = capsys.readouterr().out
    assert exc.value.code == 0, out
    assert "FAIL" not in out and "valid" in out


class SharesWeakestChoice(EntropyStage1):
    def message(self, sender, seq):
        m = super().message(sender, seq)
        return type(m)(sender=m.sender, seq=m.seq, choice=(m.choice + 1) % self.n_classes, certainty=m.certainty)


class BrokenEntropyESB(EntropyESB):
    """Shares the weakest class instead of the strongest: its own invariant must catch it."""

    STAGE1 = SharesWeakestChoice


def test_check_catches_a_broken_composition(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["check", f"{__name__}:BrokenEntropyESB", "--examples", "8", "--seed", "0", "--fail-fast", "--no-shrink"])
    out = capsys.readouterr().out
    assert exc.value.code == 1 and "FAIL" in out, out


def test_composition_scenario_runs_and_concludes(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "syncsbc", "run", str(ROOT / "scenarios/examples/esb-entropy.yaml"),
         "--set", "duration_s=36", "--out", str(tmp_path / "run"), "--json", "--quiet"],
        capture_output=True, text=True, timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    sync = json.loads(proc.stdout)["sync"]
    assert sync["concluded"] == 8 and sync["wrong_sync"] == 0
    assert set(sync["messages_total"]) == {"entropy", "gossip"}
