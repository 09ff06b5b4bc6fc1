"""reproduce's one progress bar counts the runs still to do over every chosen experiment."""

from __future__ import annotations

import json
from types import SimpleNamespace

from syncsbc.commands.reproduce import _pending


def test_pending_counts_runs_not_in_the_store(tmp_path):
    sweep = SimpleNamespace(specs=[SimpleNamespace(id=i) for i in ("a", "b", "c")])
    assert _pending(sweep, tmp_path / "missing") == 3
    store = tmp_path / "store"
    store.mkdir()
    (store / "results.jsonl").write_text(json.dumps({"id": "b"}) + "\n" + json.dumps({"id": "x"}) + "\n")
    assert _pending(sweep, store) == 2
