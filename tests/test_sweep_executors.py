"""One sweep, three executors (this process, two loky workers, a local Dask cluster): identical results."""

from pathlib import Path

import pytest

from syncsbc.experiments.executors import DaskExecutor, InlineExecutor, LokyExecutor, completed, make_executor
from syncsbc.experiments.store import read_records
from syncsbc.experiments.sweep import deterministic, load_sweep, run_sweep

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "scenarios" / "examples" / "dispersal-d1.yaml"


def _square(x):
    return x * x


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    path = tmp_path_factory.mktemp("sweep") / "tiny.yaml"
    path.write_text(
        f"scenario: {BASE}\n"
        "set: {duration_s: 8, robots.count: 4, classifier.model: oracle, classifier.window: 40, classifier.stride: 10}\n"
        "grid: {protocol.stack: [none, esb, esi]}\nseeds: 2\n"
    )
    return load_sweep(path)


def results(sweep, out, executor):
    with executor:
        outcome = run_sweep(sweep, out, executor)
    assert outcome.ran == len(sweep.specs) and not outcome.failures
    return {r["id"]: deterministic(r["summary"]) for r in read_records(Path(out) / "results.jsonl")}


def test_workers_and_local_dask_give_identical_summaries(tiny, tmp_path):
    inline = results(tiny, tmp_path / "inline", make_executor(1))
    loky = results(tiny, tmp_path / "loky", make_executor(2))
    dask = results(tiny, tmp_path / "dask", make_executor(2, "local"))
    assert set(inline) == {s.id for s in tiny.specs}
    assert loky == inline and dask == inline
    esb = next(s.id for s in tiny.specs if s.params["protocol.stack"] == "esb")
    assert inline[esb]["messages"]["sent"] > 0  # the protocol really ran in every executor


def test_make_executor_picks_by_options():
    assert isinstance(make_executor(1), InlineExecutor)
    with make_executor(2) as loky:
        assert isinstance(loky, LokyExecutor) and loky.workers == 2
        assert sorted(r for _, r in completed(loky, _square, range(7), max_in_flight=3)) == [x * x for x in range(7)]


def test_completed_pulls_items_lazily_and_raises_worker_errors():
    pulled = []

    def items():
        for i in range(3):
            pulled.append(i)
            yield i

    seen = []
    for item, result in completed(InlineExecutor(), _square, items()):
        seen.append(result)
        assert pulled == list(range(item + 1))  # the next item is pulled only after this one finished
    assert seen == [0, 1, 4]
    with pytest.raises(TypeError):
        list(completed(InlineExecutor(), _square, ["a"]))


def test_dask_executor_reports_its_workers():
    with DaskExecutor("local", workers=1) as dask:
        assert dask.workers == 1 and "Dask at local" in dask.where
        assert [r for _, r in completed(dask, _square, [3])] == [9]
