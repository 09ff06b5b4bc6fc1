"""The core works without the optional extras: with dask, distributed and optuna unimportable, the CLI,
scenario validation, a physics run and the protocol kit work, and the features that need an extra
say in one line which one to install."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: A sitecustomize that makes the extras' libraries unimportable, as if they were not installed.
BLOCKER = '''
import importlib.abc
import sys

BLOCKED = {"dask", "distributed", "optuna"}


class _NotInstalled(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.partition(".")[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return None


sys.meta_path.insert(0, _NotInstalled())
'''


@pytest.fixture(scope="module")
def without_extras(tmp_path_factory):
    site = tmp_path_factory.mktemp("no-extras")
    (site / "sitecustomize.py").write_text(BLOCKER, encoding="utf-8")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(site), os.environ.get("PYTHONPATH")])))
    env.pop("SYNCSBC_DEBUG", None)

    def run(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, *args], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)

    return run


def test_the_blocker_blocks(without_extras):
    got = without_extras("-c", "import optuna")
    assert got.returncode == 1 and "No module named 'optuna'" in got.stderr


def test_core_commands_work_without_extras(without_extras, tmp_path):
    assert without_extras("-m", "syncsbc", "--help").returncode == 0
    validate = without_extras("-m", "syncsbc", "scenario", "validate", "scenarios/examples/aggregation-a1.yaml")
    assert validate.returncode == 0, validate.stderr
    out = tmp_path / "run"
    run = without_extras("-m", "syncsbc", "run", "scenarios/examples/aggregation-a1.yaml", "--set", "duration_s=2",
                         "--out", str(out))
    assert run.returncode == 0, run.stderr
    assert json.loads((out / "summary.json").read_text())["duration_s"] == 2
    kit = without_extras("-m", "syncsbc", "check", "pure_sh", "--examples", "2")
    assert kit.returncode == 0, kit.stdout + kit.stderr


@pytest.mark.parametrize("args, extra", [
    (("sweep", "scenarios/sweeps/controllers.yaml", "--dask", "local"), "sweep"),
    (("tune", "scenarios/sweeps/tune-stage1.yaml"), "tune"),
])
def test_a_feature_without_its_extra_names_it(without_extras, tmp_path, args, extra):
    got = without_extras("-m", "syncsbc", *args, "--out", str(tmp_path / "out"))
    assert got.returncode == 2, got.stderr
    lines = got.stderr.strip().splitlines()
    assert len(lines) == 1 and f"pip install 'syncsbc[{extra}]'" in lines[0], got.stderr
    assert "Traceback" not in got.stderr and not (tmp_path / "out").exists()
