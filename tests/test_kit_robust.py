"""The kit cannot be fooled or crashed: no check hides another, nondeterminism across instances is a
FAIL (never a traceback), replay names the violation and its step, and a protocol that raises in a
run ends it with one line."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from syncsbc.cli import main
from syncsbc.protocols import Broadcast, InternalBeliefChanged, Protocol, ProtocolView
from syncsbc.protocols.trigger import StateMessage
from syncsbc.testing.checks import check_protocol

ROOT = Path(__file__).resolve().parents[1]


class _Undeclared(StateMessage):
    kind = "message"


class TwoBugs(Protocol):
    """Believes several classes at once and sends a message that does not name its kind."""

    SYNCHRONIZES = False

    def __init__(self, robot_id, n_classes):
        super().__init__(robot_id, n_classes)
        self.b = (False,) * n_classes

    def on_prediction(self, now, p):
        self.b = tuple(bool(x > 0.2) for x in p)
        return [InternalBeliefChanged(self.b), Broadcast(_Undeclared(self.robot_id, 1, (0.0,) * self.n_classes))]

    def view(self):
        z = np.zeros(self.n_classes)
        return ProtocolView(z, z, np.array(self.b), np.zeros(self.n_classes, bool))


def test_no_check_hides_another():
    report = check_protocol(TwoBugs, examples=10, seed=0, only=["well-formed", "sizes", "invariants"])
    assert {"well-formed", "sizes"} <= set(report.failed), [(r.name, r.detail) for r in report.results]
    assert [r.name for r in report.results] == ["well-formed", "sizes", "invariants"]


SHARED = (
    "from syncsbc.protocols import ESB\n"
    "class Shared(ESB):\n"
    "    seen = {}\n"
    "    def _on_step(self, now):\n"
    "        self.seen[self.robot_id] = self.seen.get(self.robot_id, 0) + 1\n"
    "        out = super()._on_step(now)\n"
    "        if sum(self.seen.values()) % 7 == 3:\n"
    "            self.b = tuple(False for _ in self.b)\n"
    "        return out\n"
)


def test_state_shared_across_instances_is_a_fail_not_a_traceback(tmp_path, monkeypatch, capsys):
    (tmp_path / "shared.py").write_text(SHARED)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exc:
        main(["check", "shared:Shared", "--examples", "8", "--no-shrink", "--save", "cx"])
    out, err = capsys.readouterr()
    assert exc.value.code == 1
    assert "Traceback" not in out + err
    assert "FAIL no shared state between robots" in out or "FAIL deterministic given its inputs" in out
    saved = sorted(p.name for p in (tmp_path / "cx").iterdir())
    assert saved and all(json.loads((tmp_path / "cx" / p).read_text())["protocol"] == "shared:Shared" for p in saved)


def test_replay_prints_the_violation_and_its_step(tmp_path):
    from syncsbc.testing.checks import check_protocol as check

    (tmp_path / "hasty.py").write_text(
        "from syncsbc.protocols import ESB\n"
        "class Hasty(ESB):\n"
        "    def _on_step(self, now):\n"
        "        return super()._on_step(now) + self._set_s(self.b)\n"
    )
    sys.path.insert(0, str(tmp_path))
    try:
        import hasty

        report = check(hasty.Hasty, examples=10, seed=0, only=["invariants"], shrink=False)
    finally:
        sys.path.remove(str(tmp_path))
    doc = next(r.counterexample for r in report.results if r.name == "invariants")
    assert doc["schedule"] and doc["step"] is not None
    (tmp_path / "cx.json").write_text(json.dumps(doc))
    done = subprocess.run([sys.executable, "-m", "syncsbc.testing.replay", "cx.json"], cwd=tmp_path,
                          capture_output=True, text=True)
    assert done.returncode == 1, done.stderr
    assert "FAIL invariants: robot" in done.stdout and "esb_sync_only_when_quiet" in done.stdout
    assert f"at schedule step {doc['step']} of {len(doc['schedule'])}" in done.stdout
    bad = subprocess.run([sys.executable, "-m", "syncsbc.testing.replay", "missing.json"], cwd=tmp_path,
                         capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1


def test_an_agreement_counterexample_replays_with_its_boot_offsets(tmp_path):
    from syncsbc.protocols.authors.esb import AuthorsESB

    report = check_protocol(AuthorsESB, only=["agreement"], agreement_examples=1, horizon_s=30.0, shrink=False)
    doc = report.results[0].counterexample
    assert doc["start_s"] == [0.0, 0.25]  # the simplest out-of-phase boots of two robots
    (tmp_path / "cx.json").write_text(json.dumps(doc))
    done = subprocess.run([sys.executable, "-m", "syncsbc.testing.replay", "cx.json"], cwd=tmp_path,
                          capture_output=True, text=True)
    assert done.returncode == 1, done.stderr
    assert "FAIL agreement: robots [0, 1] do not end with s = class 0 after 30 s (boots at [0, 0.25] s)" in done.stdout
    del doc["start_s"]  # a file without boot times boots every robot at 0, where this protocol concludes
    (tmp_path / "lockstep.json").write_text(json.dumps(doc))
    done = subprocess.run([sys.executable, "-m", "syncsbc.testing.replay", "lockstep.json"], cwd=tmp_path,
                          capture_output=True, text=True)
    assert done.returncode == 0 and "ok: every robot ends believing class 0" in done.stdout, done.stdout + done.stderr
    doc["start_s"] = [0.0]
    (tmp_path / "short.json").write_text(json.dumps(doc))
    bad = subprocess.run([sys.executable, "-m", "syncsbc.testing.replay", "short.json"], cwd=tmp_path,
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "start_s names 1 boot times for 2 robots" in bad.stderr, bad.stderr


BOOM = (
    "from syncsbc.protocols.examples.majority import MajorityVote\n"
    "class Boom(MajorityVote):\n"
    "    def on_message(self, now, message):\n"
    "        if now > 1.0:\n"
    "            raise ZeroDivisionError('division by zero')\n"
    "        return super().on_message(now, message)\n"
)


def test_a_protocol_that_raises_ends_the_run_with_one_line(tmp_path):
    (tmp_path / "boom.py").write_text(BOOM)
    scenario = (ROOT / "scenarios" / "examples" / "majority-vote.yaml").read_text()
    scenario = scenario.replace("syncsbc.protocols.examples.majority:MajorityVote", "boom:Boom")
    scenario = scenario.replace("duration_s: 120", "duration_s: 3")
    (tmp_path / "boom.yaml").write_text(scenario)
    done = subprocess.run([sys.executable, "-m", "syncsbc", "run", "boom.yaml", "--out", "out"], cwd=tmp_path,
                          capture_output=True, text=True)
    assert done.returncode == 1
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    assert "robot" in lines[0] and "ZeroDivisionError" in lines[0] and "t=" in lines[0] and "MessageReceived" in lines[0]
