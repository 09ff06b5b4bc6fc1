"""What a sweep stores per run: the record of a finished run, the record of one that raised, the code version."""

from __future__ import annotations

import functools
import subprocess
import traceback
from pathlib import Path
from typing import Any


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """``<package version>+g<git commit>[.dirty]`` of the code that runs, or just the version outside git."""
    from ..core.version import __version__

    here = Path(__file__).resolve().parent
    try:
        rev = subprocess.run(["git", "describe", "--always", "--dirty", "--abbrev=10"], cwd=here,
                             capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return __version__
    described = rev.stdout.strip()
    if rev.returncode != 0 or not described:
        return __version__
    return f"{__version__}+g{described.replace('-dirty', '.dirty')}"


def error_record(spec, exc: Exception) -> dict[str, Any]:
    """The failure record of the run of ``spec`` (a :class:`~.sweep.RunSpec`) that raised ``exc``; call it
    inside the ``except`` (it formats the traceback)."""
    return {"id": spec.id, "error": f"{type(exc).__name__}: {exc}", "traceback": traceback.format_exc()}


def spec_record(spec, result, wall_time_s: float) -> dict[str, Any]:
    """The store record of a finished run: ``result`` its RunResult, ``wall_time_s`` its worker's time, s."""
    return {
        "id": spec.id,
        "overrides": list(spec.overrides),
        "params": spec.params,
        "seed": spec.seed,
        "summary": result.summary.to_json(),
        "wall_time_s": round(wall_time_s, 6),
        "code_version": code_version(),
    }


__all__ = ["code_version", "error_record", "spec_record"]
