"""Sweep files: expansion into run specs with stable ids, override formatting, and the results store."""

import csv
import json
from pathlib import Path

import pytest

from syncsbc.errors import UserError
from syncsbc.experiments.store import ResultsStore, extract, read_records
from syncsbc.experiments.sweep import (SweepFile, expand, format_override, load_sweep, points, run_spec)
from syncsbc.scenario import parse_override

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "scenarios" / "examples" / "dispersal-d1.yaml"


def write_sweep(tmp_path: Path, body: str, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(f"scenario: {BASE}\n" + body)
    return path


@pytest.mark.parametrize("value", [3, 0.25, True, "esb", "1", [1, 2], {"model": "bernoulli", "p": 0.1}, None, "a: b"])
def test_format_override_reads_back_the_same_value(value):
    keys, back = parse_override(format_override("a.b", value))
    assert keys == ["a", "b"] and back == value and type(back) is type(value)


def test_grid_is_a_product_crossed_with_zip_rows_and_seeds():
    sf = SweepFile.model_validate({"scenario": "x", "grid": {"a": [1, 2], "b": ["u", "v", "w"]},
                                   "zip": {"c": [10, 20], "d": [0.1, 0.2]}, "seeds": [3, 7]})
    pts = points(sf)
    assert len(pts) == 2 * 3 * 2
    assert pts[0] == {"a": 1, "b": "u", "c": 10, "d": 0.1}
    assert pts[1] == {"a": 1, "b": "u", "c": 20, "d": 0.2}  # zipped keys move together
    assert {(p["c"], p["d"]) for p in pts} == {(10, 0.1), (20, 0.2)}
    assert sf.seed_list() == [3, 7]
    assert SweepFile.model_validate({"scenario": "x", "seeds": 4}).seed_list() == [0, 1, 2, 3]


def test_specs_have_stable_distinct_ids_and_carry_resolved_scenarios(tmp_path):
    path = write_sweep(tmp_path, "set: {duration_s: 2}\ngrid: {robots.count: [2, 3]}\nseeds: 2\n")
    first, again = load_sweep(path), load_sweep(path)
    ids = [s.id for s in first.specs]
    assert ids == [s.id for s in again.specs] and len(set(ids)) == 4
    spec = first.specs[1]
    assert spec.params == {"robots.count": 2} and spec.seed == 1
    assert spec.scenario["robots"]["count"] == 2 and spec.scenario["seed"] == 1 and spec.scenario["duration_s"] == 2
    assert spec.overrides == ("duration_s=2", "robots.count=2")
    assert not set(ids) & {s.id for s in load_sweep(path, extra_overrides=["output.tof_stream=false"]).specs}
    changed = write_sweep(tmp_path, "set: {duration_s: 3}\ngrid: {robots.count: [2, 3]}\nseeds: 2\n", "t.yaml")
    assert not set(ids) & {s.id for s in load_sweep(changed).specs}  # another scenario, other ids


def test_run_spec_summary_equals_a_direct_simulation(tmp_path):
    import syncsbc

    path = write_sweep(tmp_path, "set: {duration_s: 3}\ngrid: {robots.count: [2]}\nseeds: [5]\n")
    spec = load_sweep(path).specs[0]
    record = run_spec(spec)
    direct = syncsbc.simulate(syncsbc.load_scenario(BASE, overrides=["duration_s=3", "robots.count=2"], seed=5)).summary
    drop = ("wall_time_s", "real_time_factor", "wall_s")
    assert {k: v for k, v in record["summary"].items() if k not in drop} == {k: v for k, v in direct.to_json().items() if k not in drop}
    assert record["id"] == spec.id and record["seed"] == 5 and record["code_version"].startswith(syncsbc.__version__)
    assert record["wall_time_s"] > 0


@pytest.mark.parametrize("body, fragment", [
    ("grid: {robots.cout: [2, 3]}\n", "robots.cout: unknown key"),
    ("grid: {robots.count: [two]}\n", "robots.count"),
    ("grid: {}\n", "empty grid"),
    ("grid: {robots.count: []}\n", "empty list"),
    ("zip: {robots.count: [2, 3], duration_s: [1]}\n", "differ in length"),
    ("seeds: 0\n", "at least 1"),
    ("seeds: [1, 1]\n", "distinct"),
    ("grid: {robots.count: [2]}\nset: {robots.count: 3}\n", "set twice"),
    ("grid: {robots: [{count: 2}]}\nset: {robots.count: 3}\n", "overlaps"),
    ("grid: {seed: [1, 2]}\n", "seeds:"),
    ("grdi: {robots.count: [2]}\n", "grdi: unknown key"),
    ("metrics: ['sync..delta_s']\n", "bad metric path"),
])
def test_bad_sweep_files_give_one_line_errors(tmp_path, body, fragment):
    with pytest.raises(UserError) as exc:
        load_sweep(write_sweep(tmp_path, body))
    assert fragment in str(exc.value) and "\n" not in str(exc.value)
    assert str(tmp_path / "s.yaml") in str(exc.value)


def test_missing_base_scenario_is_a_user_error(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("scenario: nowhere.yaml\n")
    with pytest.raises(UserError, match="nowhere.yaml: file not found"):
        load_sweep(path)


def test_expand_names_the_failing_run(tmp_path):
    sf = SweepFile.model_validate({"scenario": str(BASE), "grid": {"robots.count": [2, -1]}})
    with pytest.raises(UserError, match=r"run robots.count=-1: .*robots.count"):
        expand(sf, tmp_path, source="s.yaml")


def record(run_id: str, delta: float | None = 1.5, seed: int = 0) -> dict:
    return {"id": run_id, "seed": seed, "params": {"k": run_id[-1]}, "overrides": [], "wall_time_s": 0.1,
            "summary": {"t_gt_s": 2.0, "sync": {"delta_s": delta, "segments": [{"t_gt": 9}]}}}


def test_store_appends_lines_and_derives_the_csv(tmp_path):
    with ResultsStore(tmp_path / "st", ["sync.delta_s", "sync.segments.0.t_gt", "missing.path"], ["k"]) as store:
        store.append(record("run-a"))
        store.append(record("run-b", delta=float("nan")))
        store.order = ["run-b", "run-a", "run-c"]
    lines = (tmp_path / "st" / "results.jsonl").read_text().splitlines()
    assert [json.loads(line)["id"] for line in lines] == ["run-a", "run-b"]
    assert json.loads(lines[1])["summary"]["sync"]["delta_s"] is None  # strict JSON, no NaN
    rows = list(csv.reader(open(tmp_path / "st" / "summary.csv")))
    assert rows[0] == ["id", "seed", "k", "wall_time_s", "sync.delta_s", "sync.segments.0.t_gt", "missing.path"]
    assert rows[1] == ["run-b", "0", "b", "0.1", "", "9", ""] and rows[2][0] == "run-a" and len(rows) == 3


def test_store_cuts_a_torn_last_line_and_keeps_appending(tmp_path):
    with ResultsStore(tmp_path, []) as store:
        store.append(record("run-a"))
    with open(tmp_path / "results.jsonl", "ab") as fh:
        fh.write(b'{"id":"run-b","summ')  # what a kill in the middle of a write leaves
    assert [r["id"] for r in read_records(tmp_path / "results.jsonl")] == ["run-a"]
    with ResultsStore(tmp_path, []) as store:
        assert store.done() == {"run-a"}
        store.append(record("run-b"))
    assert [r["id"] for r in read_records(tmp_path / "results.jsonl")] == ["run-a", "run-b"]


def test_store_refuses_a_second_writer_and_a_corrupt_middle_line(tmp_path):
    with ResultsStore(tmp_path, []):
        with pytest.raises(UserError, match="another process"):
            ResultsStore(tmp_path, []).open()
    (tmp_path / "results.jsonl").write_text('{"id": "a"}\nnot json\n')
    with pytest.raises(UserError, match="line 2 is not valid JSON"):
        ResultsStore(tmp_path, []).open()


def test_extract_follows_dotted_paths_and_list_indices():
    summary = {"a": {"b": [{"c": 1}, {"c": 2}]}, "n": None}
    assert extract(summary, "a.b.1.c") == 2 and extract(summary, "a.b.-1.c") == 2
    assert extract(summary, "a.b.5.c") is None and extract(summary, "a.x") is None and extract(summary, "n") is None


def test_complete_size_finds_the_last_newline_across_blocks(tmp_path):
    from syncsbc.experiments.store import complete_size

    path = tmp_path / "f"
    path.write_bytes(b"ab\n" + b"x" * 100)
    assert complete_size(path, block=8) == 3
    path.write_bytes(b"x" * 30)
    assert complete_size(path, block=8) == 0
    path.write_bytes(b"a\nb\n")
    assert complete_size(path, block=3) == 4


@pytest.mark.parametrize("path", sorted((ROOT / "scenarios" / "sweeps").glob("*.yaml")), ids=lambda p: p.name)
def test_shipped_sweep_and_tune_files_validate(path):
    from syncsbc.experiments.tune import load_tune

    if path.name.startswith("tune-"):
        tune = load_tune(path)
        assert tune.specs and all(tune.specs.values())
    else:
        sweep = load_sweep(path)
        assert sweep.specs and len({s.id for s in sweep.specs}) == len(sweep.specs)
