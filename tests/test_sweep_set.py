"""A command-line --set replaces the sweep file's own set: entry (docs/sweeps.md), on a shipped sweep."""

from __future__ import annotations

from pathlib import Path

import pytest

from syncsbc.errors import UserError
from syncsbc.experiments.sweep import load_sweep

SWEEP = Path(__file__).resolve().parents[1] / "scenarios" / "sweeps" / "loss-esb-esi.yaml"


def test_set_on_the_command_line_wins_over_the_files_set():
    default = load_sweep(SWEEP)
    short = load_sweep(SWEEP, extra_overrides=["duration_s=30"])
    assert {s.scenario["duration_s"] for s in default.specs} == {120.0}
    assert {s.scenario["duration_s"] for s in short.specs} == {30.0}
    assert len(short.specs) == len(default.specs)
    assert all(o.count("duration_s=") == 0 or o == "duration_s=30" for s in short.specs for o in s.overrides)
    assert {s.id for s in short.specs}.isdisjoint(s.id for s in default.specs)  # other runs, other ids


def test_set_of_a_varied_key_is_still_refused():
    with pytest.raises(UserError, match="set twice"):
        load_sweep(SWEEP, extra_overrides=["protocol.stack=esb"])
