"""A user protocol that misbehaves inside a run ends it with one line and exit code 1, no traceback.

Two ways to misbehave, one outcome: raising while handling an event (ProtocolCrash) and answering
with something the host cannot carry out (ProtocolError). Both name the robot, its time and the event.
"""

from __future__ import annotations

import re
import subprocess
import sys
import textwrap

import pytest

MODULE = textwrap.dedent('''
    import numpy as np
    from syncsbc.protocols.base import Protocol, ProtocolView


    class Quiet(Protocol):
        def on_prediction(self, now, p):
            return []

        def view(self):
            m = self.n_classes
            return ProtocolView(P=np.zeros(m), I=np.zeros(m), b=(False,) * m, s=(False,) * m, anomaly=0.0)


    class Raises(Quiet):
        def on_start(self, now):
            raise ZeroDivisionError("boom")


    class Unknown(Quiet):
        def on_start(self, now):
            return [["not", "an", "action"]]
''')


@pytest.mark.parametrize(("cls", "expect"), [
    ("Raises", "ZeroDivisionError"),
    ("Unknown", "unknown action ['not', 'an', 'action']"),
])
def test_misbehaving_protocol_ends_the_run_with_one_line_exit_1(tmp_path, cls, expect):
    (tmp_path / "badproto.py").write_text(MODULE, encoding="utf-8")
    (tmp_path / "bad.yaml").write_text(
        f"name: bad\nduration_s: 3\nclassifier: {{model: oracle}}\nprotocol: {{stack: 'badproto:{cls}'}}\n",
        encoding="utf-8")
    out = subprocess.run([sys.executable, "-m", "syncsbc", "run", "bad.yaml", "--out", "run"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert out.returncode == 1, out.stderr
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, out.stderr
    assert "Traceback" not in out.stderr and re.search(r"robot \d+", lines[0]) and "Started" in lines[0], lines[0]
    assert expect in lines[0], lines[0]
