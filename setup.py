"""The package list, by discovery: setuptools' own discovery does not follow ``package-dir``.

pyproject.toml's ``[tool.setuptools] package-dir`` maps folders onto package names (protocols/ installs
as syncsbc.protocols); every package under each mapped folder is installed under its mapped name, so a
new package needs no list kept by hand. Everything else about the build is in pyproject.toml.
"""

import tomllib
from pathlib import Path

from setuptools import find_packages, setup

ROOT = Path(__file__).resolve().parent
MAPPING = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["setuptools"]["package-dir"]


def packages() -> list[str]:
    """Every mapped package and, under its folder, every folder with an ``__init__.py``."""
    found = set(MAPPING)
    for name, folder in MAPPING.items():
        found.update(f"{name}.{sub}" for sub in find_packages(str(ROOT / folder)))
    return sorted(found)


setup(packages=packages())
