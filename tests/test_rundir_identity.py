"""Same scenario and seed, same run directory, byte for byte, as when the fixtures were made.

Guards refactors: every example scenario (shortened) is run and every file it writes is compared
with tests/fixtures/rundir_hashes.json (see tests/fixtures/rundir_identity.py for what is hashed and
how to regenerate the fixtures when a change is meant to change outputs).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent / "fixtures"))
import rundir_identity  # noqa: E402

EXPECTED = json.loads(rundir_identity.FIXTURE.read_text(encoding="utf-8"))


def test_fixtures_cover_every_case():
    assert sorted(EXPECTED) == sorted(rundir_identity.CASES)


@pytest.mark.parametrize("scenario_file", sorted(rundir_identity.CASES))
def test_run_directory_is_byte_identical(scenario_file, tmp_path):
    got = rundir_identity.fingerprint_run(scenario_file, rundir_identity.CASES[scenario_file], tmp_path / "run")
    want = EXPECTED[scenario_file]
    assert sorted(got) == sorted(want), f"{scenario_file}: files differ"
    changed = [name for name in want if got[name] != want[name]]
    assert not changed, f"{scenario_file}: these files changed: {changed}"
