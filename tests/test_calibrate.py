"""Fitting bands from synthetic run directories whose stabilization times are known."""

import json

import numpy as np
import pytest

from syncsbc.errors import UserError
from syncsbc.measure.bands import load_bands
from syncsbc.measure.calibrate import (
    annotation_cost,
    attach_annotations,
    calibrate,
    episodes_from_runs,
    fit_tail_bands,
    read_annotations,
    report,
)
from syncsbc.measure.metrics import METRIC_NAMES
from syncsbc.report.rundir import RunDir

#: (start, end) of scatter, radial variance, average speed per behavior; a logistic step between them.
SHAPES = {
    "aggregation": ((0.25, 0.02), (0.015, 0.003), (0.05, 0.02)),
    "cyclic_pursuit": ((0.25, 0.12), (0.015, 0.001), (0.03, 0.06)),
    "dispersal": ((0.25, 0.5), (0.015, 0.04), (0.05, 0.05)),
}
WIDTH_S = 1.5  # logistic width; a human sees it settled 3 widths after the midpoint


def series(behavior, t, mid_s, rng):
    """Metric columns for one behavior switching at mid_s, with 3% multiplicative noise."""
    step = 1 / (1 + np.exp(-(t - mid_s) / WIDTH_S))
    cols = {}
    for name, (a, b) in zip(("scatter", "radial_variance", "average_speed"), SHAPES[behavior]):
        cols[name] = (a + (b - a) * step) * (1 + 0.03 * rng.standard_normal(t.shape))
    turn = 0.05 if behavior == "cyclic_pursuit" else 0.002
    cols["group_rotation"] = -turn * step + 0.002 * rng.standard_normal(t.shape)
    cols["angular_momentum"] = 0.3 * cols["group_rotation"]
    return cols


def write_run(path, segments, duration_s=60.0, rate_hz=5.0, seed=0):
    """segments: [(behavior, start_s, mid_s)]; writes metrics.csv and summary.json. Returns human annotations."""
    rng = np.random.default_rng(seed)
    path.mkdir(parents=True)
    t = np.arange(0, duration_s + 1e-9, 1 / rate_hz)
    cols = {k: np.zeros_like(t) for k in METRIC_NAMES}
    segs = []
    for i, (b, start, mid) in enumerate(segments):
        end = segments[i + 1][1] if i + 1 < len(segments) else duration_s
        sel = (t >= start) & ((t < end) if i + 1 < len(segments) else (t <= end))
        for k, v in series(b, t, mid, rng).items():
            cols[k][sel] = v[sel]
        segs.append({"behavior": b, "controller": "X", "start_s": start, "end_s": end, "t_gt_s": None})
    with open(path / "metrics.csv", "w") as fh:
        fh.write(",".join(["time_s", *METRIC_NAMES, "converged"]) + "\n")
        for k in range(len(t)):
            fh.write(",".join([f"{t[k]:.4f}", *(f"{cols[n][k]:.6g}" for n in METRIC_NAMES), "0"]) + "\n")
    summary = {"seed": seed, "robots": 8, "duration_s": duration_s, "behavior": segments[0][0], "t_gt_s": None,
               "arena_w_m": 1.71, "arena_h_m": 1.42, "segments": segs}
    (path / "summary.json").write_text(json.dumps(summary))
    return [mid + 3 * WIDTH_S for _, _, mid in segments]


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    """Nine single-behavior runs (3 behaviors x 3 seeds) with midpoints between 8 and 20 s."""
    root = tmp_path_factory.mktemp("runs")
    ann = {}
    for j, b in enumerate(SHAPES):
        for seed in range(3):
            name = f"{b}-{seed}"
            ann[name] = write_run(root / name, [(b, 0.0, 8.0 + 4 * seed + j)], seed=10 * j + seed)[0]
    return root, ann


def load(root, names=None):
    paths = sorted(p for p in root.iterdir() if names is None or p.name in names)
    return [RunDir(p) for p in paths], {p.name: p for p in paths}


def test_tail_fit_separates_behaviors(corpus):
    root, _ = corpus
    runs, _ = load(root)
    eps = episodes_from_runs(runs)
    assert len(eps) == 9
    fitted = fit_tail_bands(eps)
    assert set(fitted) == set(SHAPES)
    agg, disp = fitted["aggregation"].bands["scatter"], fitted["dispersal"].bands["scatter"]
    assert agg.hi < disp.lo and np.isinf(agg.lo) and np.isinf(disp.hi)
    assert fitted["cyclic_pursuit"].hold_s == 5.0
    # Every episode converges under its own behavior's bands, after its transition started, and never
    # under another behavior's (the tails are told apart).
    for e in eps:
        for b, bb in fitted.items():
            inside = np.asarray(bb.inside(e.metrics))
            tail = inside[e.tail(0.5)]
            if b == e.behavior:
                assert tail.mean() > 0.9
            else:
                assert tail.mean() < 0.1


def test_annotated_fit_matches_annotations(corpus, tmp_path):
    root, ann = corpus
    runs, paths = load(root)
    eps = episodes_from_runs(runs)
    csv = tmp_path / "ann.csv"
    csv.write_text("run,stabilized_s\n" + "".join(f"{k},{v}\n" for k, v in ann.items()))
    attach_annotations(eps, read_annotations(csv), paths)
    assert all(e.annotation_s is not None for e in eps)
    tail_only = calibrate(episodes_from_runs(runs))
    fitted = calibrate(eps, runs=sorted(paths))
    assert fitted.fit["method"] == "annotations" and fitted.fit["annotated_episodes"] == 9
    for b in SHAPES:
        mine = [e for e in eps if e.behavior == b]
        before = annotation_cost(mine, tail_only[b])
        after = annotation_cost(mine, fitted[b])
        assert after <= before + 1e-9
        assert after < 1.5, (b, after, fitted[b])
    rows = report(fitted, eps)
    assert all(r.t_gt_s is not None and abs(r.error_s) < 4.0 for r in rows)
    out = tmp_path / "bands.json"
    fitted.save(out)
    assert load_bands(str(out)).to_dict() == fitted.to_dict()


def test_segments_and_base(tmp_path):
    ann = write_run(tmp_path / "switch", [("cyclic_pursuit", 0.0, 10.0), ("aggregation", 30.0, 38.0)], duration_s=60)
    runs, paths = load(tmp_path)
    eps = episodes_from_runs(runs)
    assert [(e.behavior, e.start_s, e.end_s) for e in eps] == [("cyclic_pursuit", 0.0, 30.0), ("aggregation", 30.0, 60.0)]
    assert eps[1].time_s[0] == 30.0 and eps[0].time_s[-1] < 30.0
    csv = tmp_path / "a.csv"
    csv.write_text(f"run,stabilized_s\nswitch,{ann[0]}\n{paths['switch']},{ann[1]}\n")
    attach_annotations(eps, read_annotations(csv), paths)
    assert [e.annotation_s for e in eps] == ann
    bands = calibrate(eps, base=load_bands("builtin"))
    assert bands.fit["copied_from_base"] == ["dispersal"]
    assert bands["dispersal"] == load_bands("builtin")["dispersal"]


@pytest.mark.parametrize(
    "text, needle",
    [
        ("name,t\nx,1\n", "header run,stabilized_s"),
        ("run,stabilized_s\nswitch,soon\n", "line 2, column stabilized_s"),
        ("run,stabilized_s\nswitch,-1\n", ">= 0"),
        ("run,stabilized_s\n", "no annotations"),
        ("run,stabilized_s\nother,5\n", "not among the run directories"),
        ("run,stabilized_s\nswitch,99\n", "outside every labelled segment"),
        ("run,stabilized_s\nswitch,5\nswitch,6\n", "two annotations"),
    ],
)
def test_bad_annotations(tmp_path, text, needle):
    write_run(tmp_path / "switch", [("cyclic_pursuit", 0.0, 10.0)], duration_s=30)
    runs, paths = load(tmp_path, {"switch"})
    csv = tmp_path / "a.csv"
    csv.write_text(text)
    with pytest.raises(UserError, match=needle):
        attach_annotations(episodes_from_runs(runs), read_annotations(csv), paths, source=str(csv))


def test_cli(tmp_path, corpus, capsys):
    from syncsbc.cli import main

    root, ann = corpus
    csv = tmp_path / "ann.csv"
    csv.write_text("run,stabilized_s\n" + "".join(f"{k},{v}\n" for k, v in list(ann.items())[::3]))
    out = tmp_path / "fitted.json"
    with pytest.raises(SystemExit) as ex:
        main(["calibrate", str(root), "--annotations", str(csv), "--out", str(out)])
    assert ex.value.code == 0
    text = capsys.readouterr().out
    assert "t_GT per run" in text and "mean |t_GT - annotation|" in text
    assert load_bands(str(out)).fit["annotated_episodes"] == 3
    with pytest.raises(SystemExit) as ex:
        main(["calibrate", str(tmp_path / "nothing")])
    assert ex.value.code == 2
    assert "not a run directory" in capsys.readouterr().err
