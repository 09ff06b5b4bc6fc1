"""Packaging: protocols/ installs as syncsbc.protocols, packages are found (no list kept by hand), the
wheel holds every module and data file, the heavy cluster and tuning libraries are extras."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
MAPPING: dict[str, str] = PYPROJECT["tool"]["setuptools"]["package-dir"]
#: Package data that must ship, as globs relative to the syncsbc/ folder.
DATA = ("learn/weights/*", "measure/default_bands.json", "measure/bands/*.json", "scenario/*.yaml")


def _source_files(suffix: str = ".py") -> set[str]:
    """Each mapped folder's files with ``suffix``, as paths inside the installed package."""
    found = set()
    for name, folder in MAPPING.items():
        base = ROOT / folder
        for path in base.rglob(f"*{suffix}"):
            rel = path.relative_to(base)
            if "__pycache__" in rel.parts or not (path.parent / "__init__.py").is_file():
                continue
            found.add("/".join((*name.split("."), *rel.parts)))
    return found


def test_no_package_list_is_kept_by_hand():
    assert "packages" not in PYPROJECT["tool"]["setuptools"]
    assert MAPPING["syncsbc.protocols"] == "protocols"


def test_torch_is_pinned_exactly():
    deps = PYPROJECT["project"]["dependencies"]
    assert "torch==2.13.0" in deps
    assert "torch==2.13.0" in (ROOT / "constraints.txt").read_text()


def test_cluster_and_tuning_libraries_are_extras():
    names = {re.split(r"[\[<>=~! ;]", d, maxsplit=1)[0].lower() for d in PYPROJECT["project"]["dependencies"]}
    assert not names & {"dask", "distributed", "optuna"}
    extras = PYPROJECT["project"]["optional-dependencies"]
    assert any(d.startswith("dask[distributed]") for d in extras["sweep"])
    assert any(d.startswith("optuna") for d in extras["tune"])
    # the README's one install command ('.[test]') must still bring everything the tests use
    assert "syncsbc[sweep,tune]" in extras["test"]


def test_protocols_import_as_subpackage():
    import syncsbc.protocols.base as base

    assert Path(base.__file__).resolve() == ROOT / "protocols" / "base.py"


def test_wheel_holds_every_module_and_the_package_data(tmp_path):
    # Build from a copy: an in-tree build/ folder would carry files that no longer exist into the wheel.
    src = tmp_path / "src"
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for folder in dict.fromkeys(MAPPING.values()):
        shutil.copytree(ROOT / folder, src / folder, ignore=ignore)
    for name in ("pyproject.toml", "setup.py", "README.md"):
        shutil.copy2(ROOT / name, src / name)
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(tmp_path / "dist"), str(src)],
        check=True, capture_output=True,
    )
    (wheel,) = (tmp_path / "dist").glob("syncsbc-*.whl")
    from syncsbc.core.version import __version__

    assert wheel.name.startswith(f"syncsbc-{__version__}-")  # the version is read from syncsbc.core.version
    names = set(zipfile.ZipFile(wheel).namelist())
    modules = {n for n in names if n.endswith(".py")}
    assert modules == _source_files(), (sorted(_source_files() - modules), sorted(modules - _source_files()))
    assert "syncsbc/protocols/belief/__init__.py" in modules and "syncsbc/core/rng.py" in modules
    data = {"syncsbc/" + p.relative_to(ROOT / "syncsbc").as_posix() for g in DATA for p in (ROOT / "syncsbc").glob(g)}
    assert data and any(d.endswith(".safetensors") for d in data)
    assert data <= names, sorted(data - names)
    assert not any(n.startswith("protocols/") for n in names)
