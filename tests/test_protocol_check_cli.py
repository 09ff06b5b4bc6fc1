"""``syncsbc check``: exit 0 valid, 1 invalid with a replayable counterexample, 2 usage error."""

import json
import subprocess
import sys

import pytest

from syncsbc.cli import main


def run(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["check", *args])
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


def test_valid_protocol_exits_0(capsys):
    code, out, _ = run(["pure_sh", "--examples", "3"], capsys)
    assert code == 0
    assert "valid" in out and "FAIL" not in out


@pytest.mark.parametrize(
    "args, fragment",
    [(["nope"], "unknown protocol"), (["os:path"], "not a subclass"), (["no_such_module_x:Y"], "cannot import"),
     (["esb", "--examples", "0"], "--examples"), (["esb", "--classes", "1"], "--classes")],
)
def test_usage_errors_exit_2(args, fragment, capsys):
    code, _, err = run(args, capsys)
    assert code == 2
    assert fragment in err


def test_invalid_protocol_exits_1_with_a_replayable_counterexample(tmp_path, monkeypatch, capsys):
    (tmp_path / "leaky.py").write_text(
        "from syncsbc.protocols import ESB\n"
        "class Leaky(ESB):\n"
        "    shared = []\n"
        "    def on_prediction(self, now, p):\n"
        "        self.shared.append(now)\n"
        "        return super().on_prediction(now, p)\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    code, out, _ = run(["leaky:Leaky", "--examples", "20", "--save", str(tmp_path / "cx")], capsys)
    assert code == 1
    assert "FAIL no shared state between robots" in out and "invalid" in out
    saved = json.loads((tmp_path / "cx" / "Leaky-isolated.json").read_text())
    assert saved["protocol"] == "leaky:Leaky" and saved["events"]
    replayed = subprocess.run(
        [sys.executable, "-m", "syncsbc.testing.replay", str(tmp_path / "cx" / "Leaky-isolated.json")],
        capture_output=True, text=True, env={"PYTHONPATH": str(tmp_path), "PATH": ""},
    )
    assert replayed.returncode == 1, replayed.stderr  # the replayed schedule still fails
    assert "Started()" in replayed.stdout
    assert "FAIL isolated: robot" in replayed.stdout and "schedule" in replayed.stdout
