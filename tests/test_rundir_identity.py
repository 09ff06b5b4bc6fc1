"""Same scenario and seed, same run directory, byte for byte, as when the fixtures were made.

Guards refactors: every example scenario (shortened) is run and every file it writes is compared
with tests/fixtures/rundir_hashes.json (see tests/fixtures/rundir_identity.py for what is hashed and
how to regenerate the fixtures when a change is meant to change outputs).
"""

from __future__ import annotations

import gzip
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
    if "beliefs.csv" in changed:  # its probabilities may differ in the last printed digit between CPUs
        why = rundir_identity.beliefs_mismatch(scenario_file, tmp_path / "run" / "beliefs.csv")
        assert why is None, f"{scenario_file}: beliefs.csv changed: {why}"
        changed.remove("beliefs.csv")
    assert not changed, f"{scenario_file}: these files changed: {changed}"


def test_beliefs_tolerance_catches_real_changes(tmp_path):
    """The cross-CPU comparison passes a last-digit difference of a probability and fails anything more."""
    case = "scenarios/examples/partition.yaml"
    lines = gzip.decompress(rundir_identity.beliefs_fixture(case).read_bytes()).decode("utf-8").splitlines()
    header = lines[0].split(",")
    row = next(i for i, line in enumerate(lines) if i and float(line.split(",")[header.index("P_aggregation")]) > 0.1)
    cells = lines[row].split(",")
    p = header.index("P_aggregation")

    def write(edit):
        edited = list(lines)
        edited[row] = ",".join(edit(list(cells)))
        path = tmp_path / "beliefs.csv"
        path.write_text("\n".join(edited) + "\n", encoding="utf-8")
        return rundir_identity.beliefs_mismatch(case, path)

    assert write(lambda c: c) is None
    assert write(lambda c: c[:p] + [f"{float(c[p]) + 1e-5:.5f}"] + c[p + 1:]) is None
    assert "P_aggregation" in write(lambda c: c[:p] + [f"{float(c[p]) + 1e-4:.5f}"] + c[p + 1:])
    assert "robot" in write(lambda c: c[:1] + [str(int(c[1]) + 1)] + c[2:])
    assert "time_s" in write(lambda c: [f"{float(c[0]) + 1e-4:.4f}"] + c[1:])
