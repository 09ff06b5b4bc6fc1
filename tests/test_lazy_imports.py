"""Startup: `syncsbc --help`, a physics-only run and an oracle run import neither torch nor dask nor optuna;
a run with the learned model imports torch (once, when its classifier is built)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("torch", "dask", "distributed", "optuna")

# Runs the CLI in this interpreter, then prints which heavy modules it imported.
PROBE = """
import json, sys
from syncsbc.cli import main
try:
    main(sys.argv[1:])
except SystemExit as exc:
    if exc.code:
        raise
print("HEAVY=" + json.dumps(sorted(m for m in %r if m in sys.modules)))
""" % (HEAVY,)


def _heavy(args: list[str], tmp_path: Path) -> list[str]:
    proc = subprocess.run([sys.executable, "-c", PROBE, *args], cwd=tmp_path, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    line = [ln for ln in proc.stdout.splitlines() if ln.startswith("HEAVY=")][-1]
    return json.loads(line[len("HEAVY="):])


RUN = ["run", str(ROOT / "scenarios/examples/aggregation-a1.yaml"), "--quiet", "--set", "duration_s=1"]


@pytest.mark.parametrize("args", [
    ["--help"],
    RUN + ["--out", "physics"],  # protocol.stack: none
    RUN + ["--out", "oracle", "--set", "protocol.stack=esi", "--set", "classifier.model=oracle"],
], ids=["help", "physics-only", "oracle"])
def test_light_commands_import_no_heavy_module(args, tmp_path):
    assert _heavy(args, tmp_path) == []


def test_a_learned_model_imports_torch(tmp_path):
    assert "torch" in _heavy(RUN + ["--out", "tcn", "--set", "protocol.stack=esi"], tmp_path)
