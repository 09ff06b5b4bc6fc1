"""Packaging: protocols/ installs as syncsbc.protocols, every package is listed, data files ship."""

from __future__ import annotations

import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _declared() -> set[str]:
    return set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])


def _on_disk() -> set[str]:
    found = set()
    for init in (ROOT / "syncsbc").rglob("__init__.py"):
        found.add(".".join(init.parent.relative_to(ROOT).parts))
    for init in (ROOT / "protocols").rglob("__init__.py"):
        found.add(".".join(("syncsbc", *init.parent.relative_to(ROOT).parts)))
    return found


def test_every_package_is_listed():
    assert _on_disk() == _declared()


def test_torch_is_pinned_exactly():
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    assert "torch==2.13.0" in deps
    assert "torch==2.13.0" in (ROOT / "constraints.txt").read_text()


def test_protocols_import_as_subpackage():
    import syncsbc.protocols.base as base

    assert Path(base.__file__).resolve() == ROOT / "protocols" / "base.py"


@pytest.mark.slow
def test_wheel_contains_protocols_and_data(tmp_path):
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(tmp_path), str(ROOT)],
        check=True,
    )
    (wheel,) = tmp_path.glob("syncsbc-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "syncsbc/protocols/base.py" in names
    assert "syncsbc/measure/default_bands.json" in names
    assert not any(n.startswith("protocols/") for n in names)
