"""docs/results.md's command blocks run as written, in the doc's order (bash blocks through bash, with the
installed ``syncsbc`` on PATH; Python blocks through this interpreter), in a scratch directory beside
the repository's scenarios/: among them a sweep into a store and a run and that store as DataFrames.

Shortened by one explicit substitution, applied to every block before it runs: ``duration_s=60`` ->
``duration_s=6`` (each run simulates 6 s instead of 60 s; the block's steps are all still run). The other
pages' blocks (the README's included) are run by tests/test_docs_commands.py, which leaves this page to
this test.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "results.md"
SHORTER = {"duration_s=60": "duration_s=6"}


def blocks(text: str) -> list[tuple[str, str]]:
    return [(m[1], m[2]) for m in re.finditer(r"```(bash|python)\n(.*?)```", text, re.S)]


def shorten(code: str) -> str:
    for long, short in SHORTER.items():
        code = code.replace(long, short)
    return code


def test_every_block_of_results_md_runs(tmp_path):
    (tmp_path / "scenarios").symlink_to(ROOT / "scenarios")
    found = blocks(DOC.read_text(encoding="utf-8"))
    assert [lang for lang, _ in found].count("python") >= 1
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    printed = ""
    for lang, code in found:  # in the doc's order: a block may use what an earlier one wrote
        code = shorten(code)
        cmd = ["bash", "-e", "-c", code] if lang == "bash" else [sys.executable, "-c", code]
        proc = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, env=env)
        assert proc.returncode == 0, f"{code}\n{proc.stderr}"
        printed += proc.stdout
    assert "deliver" in printed and "v_mps" in printed  # the message counts and the per-robot speeds
    assert "protocol.stack" in printed and "network.loss.p" in printed  # the sweep's runs, grouped
    assert (tmp_path / "runs" / "esb-60" / "robots.csv").is_file()

