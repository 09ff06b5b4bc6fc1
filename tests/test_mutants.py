"""The mutant corpus: ``syncsbc check`` (in process, as the command line runs it) must catch every
seeded bug in tests/mutants, among others by a check that exists for it (``CATCHES``).

Each mutant is checked with 10 schedules per search, stopping at the first failing check and
without shrinking (the counterexample's size is not what is tested here), so the corpus stays a
few seconds per mutant. benchmarks/bench_mutants.py prints the kill ratio with more examples.
"""

import pytest

from syncsbc.cli import main
from syncsbc.testing.checks import CHECK_TITLES

from mutants import CORPUS

BY_TITLE = {title: name for name, title in CHECK_TITLES.items()}
EXAMPLES = 10


def failed_checks(out: str) -> list[str]:
    return [BY_TITLE[line.split("FAIL", 1)[1].strip()] for line in out.splitlines() if line.strip().startswith("FAIL ")]


def test_corpus_is_large_and_distinct():
    assert len(CORPUS) >= 20
    assert len({c.__name__ for c in CORPUS}) == len(CORPUS)
    for cls in CORPUS:
        assert set(cls.CATCHES) <= set(CHECK_TITLES), cls
        assert cls.__doc__, cls


@pytest.mark.parametrize("cls", CORPUS, ids=lambda c: c.__name__)
def test_kit_catches_mutant(cls, capsys):
    ref = f"{cls.__module__}:{cls.__qualname__}"
    with pytest.raises(SystemExit) as exc:
        main(["check", ref, "--examples", str(EXAMPLES), "--seed", "0", "--fail-fast", "--no-shrink"])
    out = capsys.readouterr().out
    assert exc.value.code == 1, f"{cls.__name__} survived:\n{out}"
    caught = failed_checks(out)
    assert set(caught) & set(cls.CATCHES), f"{cls.__name__} caught by {caught}, expected one of {cls.CATCHES}"
