"""Benchmark: batched against one-at-a-time SBC inference, and training throughput.

Batched: every robot's window falls due at the same moment and ``WindowClassifier.flush`` classifies them
in one forward pass. One-at-a-time: the same windows, one forward pass each (timed on up to
``--single-cap`` windows, which is enough for a stable rate). Reports windows per second and their ratio
at each swarm size, and training windows per second (forward + backward + Adam step) on the same model.
Weights are random (speed does not depend on them); inputs are seeded synthetic ToF streams.

    python benchmarks/bench_inference.py                      # TCN, width 128, T 600, 8 and 1000 robots
    python benchmarks/bench_inference.py --quick              # small and fast, for CI
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch

from syncsbc.learn.checkpoint import Checkpoint, make_header
from syncsbc.core.classes import CLASSES
from syncsbc.learn.inference import Classifier, WindowClassifier
from syncsbc.learn.models import build_model
from syncsbc.learn.synthetic import synthetic_stream


def _classifier(arch: str, width: int, window: int, stride: int, max_batch: int) -> Classifier:
    torch.manual_seed(0)
    model = build_model(arch, width=width).eval()
    header = make_header(model, window=window, stride=stride, sample_rate_hz=22.0, mean_m=0.7, std_m=0.4, training={})
    return Classifier(Checkpoint(model, header), max_batch=max_batch)


def _streams(n: int, length: int, rng: np.random.Generator) -> np.ndarray:
    return np.stack([synthetic_stream(i % len(CLASSES), length, 22.0, rng) for i in range(n)])


def inference(clf: Classifier, robots: int, single_cap: int, repeats: int) -> dict:
    """Windows/s batched (one flush for all robots) and one at a time, plus their ratio."""
    rng = np.random.default_rng(robots)
    data = _streams(robots, clf.window, rng)
    wc = WindowClassifier(clf, robots)
    ids = np.arange(robots)
    for k in range(clf.window - 1):
        wc.push_many(ids, data[:, k])
    wc.push_many(ids, data[:, -1])  # every window falls due now
    windows = np.ascontiguousarray(data)  # timed one at a time below (same shape; speed ignores content)
    wc.flush()  # warm-up
    best_batched = np.inf
    for _ in range(repeats):
        wc.push_many(ids, data[:, -1])  # stride 1: due again, same moment for all robots
        t0 = time.perf_counter()
        out = wc.flush()
        best_batched = min(best_batched, time.perf_counter() - t0)
    m = min(single_cap, robots)
    clf.predict_proba(windows[:1])
    t0 = time.perf_counter()
    single = np.concatenate([clf.predict_proba(windows[i:i + 1]) for i in range(m)])
    single_s = time.perf_counter() - t0
    max_diff = float(np.abs(single - clf.predict_proba(windows[:m])).max())
    batched_rate = robots / best_batched
    single_rate = m / single_s
    assert len(out.robots) == robots
    return {"robots": robots, "batched_windows_per_s": batched_rate, "single_windows_per_s": single_rate,
            "ratio": batched_rate / single_rate, "max_abs_diff": max_diff}


def training(arch: str, width: int, window: int, windows: int, batch: int) -> dict:
    """Training windows/s: one pass over ``windows`` seeded synthetic windows."""
    torch.manual_seed(0)
    model = build_model(arch, width=width)
    rng = np.random.default_rng(1)
    x = torch.from_numpy(_streams(windows, window, rng))
    y = torch.arange(windows) % len(CLASSES)
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)
    loss_fn = torch.nn.CrossEntropyLoss()
    model.train()
    for a in (0,):  # warm-up batch
        opt.zero_grad()
        loss_fn(model(x[a:a + batch]), y[a:a + batch]).backward()
    t0 = time.perf_counter()
    for a in range(0, windows, batch):
        opt.zero_grad()
        loss_fn(model(x[a:a + batch]), y[a:a + batch]).backward()
        opt.step()
    return {"train_windows_per_s": windows / (time.perf_counter() - t0), "windows": windows, "batch_size": batch}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arch", default="tcn")
    ap.add_argument("--width", type=int, default=128)
    ap.add_argument("--window", type=int, default=600)
    ap.add_argument("--robots", default="8,1000")
    ap.add_argument("--single-cap", type=int, default=200, help="Most windows timed one at a time.")
    ap.add_argument("--repeats", type=int, default=5, help="Batched flushes timed; the fastest counts.")
    ap.add_argument("--train-windows", type=int, default=256)
    ap.add_argument("--batch-size", type=int, default=64)
    ap.add_argument("--threads", type=int, default=None, help="torch intra-op threads (default: torch's).")
    ap.add_argument("--max-batch", type=int, default=64,
                    help="Chunk size of a flush's forward passes (the scenario's classifier.max_batch).")
    ap.add_argument("--quick", action="store_true", help="Width 16, window 120, 8 and 100 robots.")
    ap.add_argument("--json", default=None, help="Also write the results here.")
    a = ap.parse_args()
    if a.quick:
        a.width, a.window, a.robots, a.single_cap, a.train_windows = 16, 120, "8,100", 100, 128
    if a.threads:
        torch.set_num_threads(a.threads)
    clf = _classifier(a.arch, a.width, a.window, stride=1, max_batch=a.max_batch)
    res = {"arch": a.arch, "width": a.width, "window": a.window, "max_batch": a.max_batch,
           "threads": torch.get_num_threads(),
           "torch": torch.__version__, "inference": [], "training": None}
    print(f"{a.arch} width {a.width}, window {a.window} samples, max batch {a.max_batch}, "
          f"{torch.get_num_threads()} torch threads")
    print(f"{'robots':>7} {'batched win/s':>14} {'single win/s':>13} {'ratio':>7} {'max |diff|':>11}")
    inference(clf, 8, 8, 1)  # warm-up: first calls pay one-time kernel and allocator setup
    for n in (int(v) for v in a.robots.split(",")):
        r = inference(clf, n, a.single_cap, a.repeats)
        res["inference"].append(r)
        print(f"{n:>7} {r['batched_windows_per_s']:>14.1f} {r['single_windows_per_s']:>13.1f} {r['ratio']:>7.2f} "
              f"{r['max_abs_diff']:>11.2e}")
    res["training"] = training(a.arch, a.width, a.window, a.train_windows, a.batch_size)
    print(f"training: {res['training']['train_windows_per_s']:.1f} windows/s "
          f"(batch {a.batch_size}, {a.train_windows} windows)")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(res, fh, indent=2)


if __name__ == "__main__":
    main()
