"""CLI: datagen, train, evaluate, compare-models end to end on tiny data; user errors exit 2 with one line."""

import json

import pytest
import torch

from syncsbc.cli import main
from syncsbc.learn.dataset import save_dataset
from syncsbc.learn.synthetic import synthetic_dataset

torch.set_num_threads(1)
TINY = ["--width", "8", "--window", "32", "--stride", "8", "--epochs", "2", "--batch-size", "32"]


def _run(args, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(args)
    out = capsys.readouterr()
    return exit_.value.code, out.out, out.err


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    return save_dataset(synthetic_dataset(streams_per_class=2, samples=300, seed=0), tmp_path_factory.mktemp("d") / "ds")


def test_train_then_evaluate(tmp_path, data, capsys):
    code, out, _ = _run(["train", str(data), "--arch", "tcn", *TINY, "--seed", "1", "--out", str(tmp_path / "m.pt")], capsys)
    assert code == 0 and "wrote" in out
    code, out, _ = _run(["evaluate", str(tmp_path / "m.pt"), str(data), "--json", str(tmp_path / "m.json")], capsys)
    assert code == 0 and "accuracy" in out and "ECE(15 bins)" in out
    m = json.loads((tmp_path / "m.json").read_text())
    assert set(m) >= {"accuracy", "macro_f1", "brier", "ece", "confusion"} and m["windows"] > 0
    code, _, err = _run(["evaluate", str(tmp_path / "m.pt"), str(data), "--variants-only"], capsys)
    assert code == 2 and "no stream" in err  # the synthetic streams are no controller variants


def test_user_errors_exit_2(tmp_path, data, capsys):
    (tmp_path / "bad.pt").write_bytes(b"PK\x03\x04 not a zip at all")
    cases = [
        ["evaluate", str(tmp_path / "bad.pt"), str(data)],
        ["evaluate", str(tmp_path / "none.pt"), str(data)],
        ["train", str(tmp_path / "nodata"), "--out", str(tmp_path / "x.pt")],
        ["train", str(data), "--arch", "mlp", "--out", str(tmp_path / "x.pt")],
        ["train", str(data), "--window", "500", "--out", str(tmp_path / "x.pt")],
        ["datagen", str(tmp_path / "dg"), "--controllers", "Q7"],
    ]
    for args in cases:
        code, _, err = _run(args, capsys)
        assert code == 2, args
        assert err.startswith("error:") and err.strip().count("\n") == 0, err


def test_compare_models_writes_table_and_chart(tmp_path, data, capsys):
    out_dir = tmp_path / "cmp"
    code, out, _ = _run(["compare-models", str(data), "--archs", "tcn,cnn", *TINY, "--epochs", "1",
                         "--out", str(out_dir)], capsys)
    assert code == 0
    rows = json.loads((out_dir / "comparison.json").read_text())["rows"]
    assert [r["arch"] for r in rows] == ["tcn", "cnn"]
    assert (out_dir / "comparison.png").stat().st_size > 1000 and (out_dir / "tcn.pt").exists()
    assert "| tcn |" in (out_dir / "comparison.md").read_text()


def test_datagen_short_run(tmp_path, capsys):
    code, out, _ = _run(["datagen", str(tmp_path / "dg"), "--controllers", "D2", "--seeds", "0", "--robots", "2",
                         "--duration", "15", "--min-start", "5", "--unconverged", "keep"], capsys)
    assert code == 0 and "1/1 episodes kept" in out
    m = json.loads((tmp_path / "dg" / "manifest.json").read_text())
    assert m["format"] == "syncsbc-dataset" and len(m["streams"]) == 2 and m["code_version"]


def test_compare_models_over_seeds(tmp_path, data, capsys):
    out_dir = tmp_path / "cmp"
    args = ["compare-models", str(data), "--archs", "tcn", *TINY, "--epochs", "1", "--seeds", "3,4", "--out", str(out_dir)]
    code, out, _ = _run(args, capsys)
    assert code == 0 and "| seeds |" in out and " ± " in out
    assert sorted(p.name for p in (out_dir / "runs").iterdir()) == ["tcn-seed3.json", "tcn-seed4.json"]
    code, _, err = _run([*args[:-2], "--seeds", "1,1", "--out", str(out_dir)], capsys)
    assert code == 2 and "--seeds" in err
