"""A corpus of malformed scenario files: each ends with one line naming the file and field, exit 2."""

from __future__ import annotations

from pathlib import Path

import pytest

from syncsbc.cli import main

BAD = Path(__file__).parent / "bad_scenarios"
CASES = sorted(BAD.glob("*.yaml"))


def _expected(path: Path) -> str:
    first = path.read_text().splitlines()[0]
    assert first.startswith("# expect: "), f"{path.name} must start with '# expect: '"
    return first[len("# expect: ") :]


def test_corpus_is_large_enough():
    assert len(CASES) >= 20


@pytest.mark.parametrize("path", CASES, ids=[p.stem for p in CASES])
def test_bad_scenario_one_line_exit_2(path: Path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["scenario", "validate", str(path)])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert path.name in lines[0] or "nothere.yaml" in lines[0]
    assert _expected(path) in lines[0], lines[0]


def test_missing_file(capsys, tmp_path):
    with pytest.raises(SystemExit) as exc:
        main(["scenario", "validate", str(tmp_path / "absent.yaml")])
    assert exc.value.code == 2
    assert "absent.yaml: file not found" in capsys.readouterr().err


def test_debug_shows_traceback(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("robots: {count: -3}\n")
    from syncsbc.errors import UserError

    with pytest.raises(UserError):
        main(["--debug", "scenario", "validate", str(bad)])


def test_bad_override(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["scenario", "validate", "scenarios/examples/aggregation-a1.yaml", "--set", "robots.count=abc"])
    assert exc.value.code == 2
    assert "robots.count" in capsys.readouterr().err


def test_yaml_booleans_are_yaml_1_2_so_on_and_off_are_keys():
    """`belief: {on: 0.5}` names the key ``on`` (YAML 1.1 would read it as True); true/false stay booleans."""
    from syncsbc.scenario.yamlio import load_text

    assert load_text("belief: {on: 0.5, off: 0.3}\nflag: true\nother: no\n", "t.yaml") == {
        "belief": {"on": 0.5, "off": 0.3}, "flag": True, "other": "no"}
