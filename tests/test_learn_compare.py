"""compare_models over several training seeds: mean and sd per architecture, stored runs reused, two
processes' architectures merged into one report, the TCN's pooling applied to the TCN only."""

import json
from dataclasses import replace

import torch

from syncsbc.learn import compare as compare_mod
from syncsbc.learn.compare import compare_models, markdown_table, summarise
from syncsbc.learn.synthetic import synthetic_dataset
from syncsbc.learn.train import TrainConfig

torch.set_num_threads(1)
BASE = TrainConfig(width=8, window=32, stride=8, epochs=1, batch_size=32)
DS = synthetic_dataset(streams_per_class=2, samples=300, seed=0)


def test_seeds_give_mean_and_sd(tmp_path):
    rows = compare_models(DS, BASE, ["tcn", "cnn"], seeds=[0, 1], out_dir=tmp_path)
    assert [(r["arch"], r["seed"]) for r in rows] == [("tcn", 0), ("tcn", 1), ("cnn", 0), ("cnn", 1)]
    s = {x["arch"]: x for x in summarise(rows)}
    accs = [r["accuracy"] for r in rows if r["arch"] == "tcn"]
    assert s["tcn"]["n"] == 2 and abs(s["tcn"]["accuracy"] - sum(accs) / 2) < 1e-12
    assert abs(s["tcn"]["accuracy_sd"] - abs(accs[0] - accs[1]) / 2 ** 0.5) < 1e-12
    table = markdown_table(rows)
    assert "| seeds |" in table and " ± " in table and table.count("\n") == 4
    saved = json.loads((tmp_path / "comparison.json").read_text())
    assert len(saved["rows"]) == 4 and [x["arch"] for x in saved["summary"]] == ["tcn", "cnn"]
    assert (tmp_path / "tcn-seed1.pt").exists() and (tmp_path / "runs" / "cnn-seed0.json").exists()


def test_stored_runs_are_reused_and_merged(tmp_path, monkeypatch):
    first = compare_models(DS, BASE, ["tcn"], seeds=[0, 1], out_dir=tmp_path)
    calls = []
    real_train = compare_mod.train

    def counting_train(ds, cfg, **kw):
        calls.append((cfg.arch, cfg.seed))
        return real_train(ds, cfg, **kw)

    monkeypatch.setattr(compare_mod, "train", counting_train)
    again = compare_models(DS, BASE, ["tcn"], seeds=[0, 1], out_dir=tmp_path)
    assert calls == [] and again == first            # nothing retrained: the stored rows come back
    compare_models(DS, BASE, ["cnn"], seeds=[0, 1], out_dir=tmp_path)   # "another process", other archs
    assert calls == [("cnn", 0), ("cnn", 1)]
    report = json.loads((tmp_path / "comparison.json").read_text())
    assert {x["arch"] for x in report["summary"]} == {"tcn", "cnn"}     # the report holds both
    compare_models(DS, replace(BASE, epochs=2), ["tcn"], seeds=[0], out_dir=tmp_path)
    assert calls[-1] == ("tcn", 0)                   # other settings: trained again, not reused


def test_pool_reaches_the_tcn_only(tmp_path):
    long = synthetic_dataset(streams_per_class=2, samples=1000, seed=0)
    rows = compare_models(long, replace(BASE, window=128, stride=32), ["tcn", "cnn"], seeds=[0], out_dir=tmp_path,
                          arch_options={"tcn": {"pool": "valid"}})
    assert len(rows) == 2
    key = json.loads((tmp_path / "runs" / "tcn-seed0.json").read_text())["key"]
    assert key["config"]["model_options"] == {"pool": "valid"}
    assert json.loads((tmp_path / "runs" / "cnn-seed0.json").read_text())["key"]["config"]["model_options"] == {}
