"""How fluid ``syncsbc view`` is: milliseconds per redraw of the page (arena + every panel's cursor) while
scrubbing, for 100 robots x 300 s against 8 robots x 300 s in the same browser, and the page's load time.

Synthetic run directories in the run-directory format (robots.csv at 10 Hz, a message journal with about
10 deliveries per robot per second, one belief change per robot); headless Chromium (the system's, via
Playwright). Run: ``python benchmarks/bench_view.py`` (CHROMIUM=/path/to/chromium to choose the browser).
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

CLASSES = ("aggregation", "cyclic_pursuit", "dispersal")


def synthetic_run(out: Path, n: int, duration_s: float) -> Path:
    rng = np.random.default_rng(0)
    out.mkdir(parents=True)
    w = h = 1.6 * np.sqrt(n / 8)
    t = np.round(np.arange(0, duration_s + 1e-9, 0.1), 4)
    x = np.clip(rng.uniform(0, w, n) + np.cumsum(rng.normal(0, 0.005, (len(t), n)), axis=0), 0, w)
    y = np.clip(rng.uniform(0, h, n) + np.cumsum(rng.normal(0, 0.005, (len(t), n)), axis=0), 0, h)
    rows = np.column_stack([np.repeat(t, n), np.tile(np.arange(n), len(t)), x.ravel(), y.ravel(),
                            rng.uniform(-3, 3, len(t) * n), np.full(len(t) * n, 0.05), np.zeros(len(t) * n),
                            rng.uniform(0.05, 2.0, len(t) * n), np.zeros(len(t) * n)])
    np.savetxt(out / "robots.csv", rows, fmt=["%.4f", "%d", "%.5f", "%.5f", "%.5f", "%.5f", "%.5f", "%.4f", "%d"],
               delimiter=",", header="time_s,robot,x_m,y_m,theta_rad,v_mps,omega_radps,tof_m,detected", comments="")
    metrics = np.column_stack([t, *(rng.uniform(0, 1, len(t)) for _ in range(5)), np.zeros(len(t))])
    np.savetxt(out / "metrics.csv", metrics, fmt=["%.4f"] + ["%.6g"] * 5 + ["%d"], delimiter=",",
               header="time_s,scatter,radial_variance,average_speed,angular_momentum,group_rotation,converged", comments="")
    m = int(10 * n * duration_s)
    mt = np.sort(rng.uniform(0, duration_s, m))
    snd, rcv = rng.integers(0, n, m), rng.integers(0, n, m)
    with open(out / "messages.csv", "w", newline="") as fh:
        wr = csv.writer(fh)
        wr.writerow(["time_s", "event", "msg_id", "kind", "sender", "receiver", "bytes", "latency_s", "reason", "duplicate"])
        for i in range(m):
            wr.writerow([f"{mt[i]:.6f}", "deliver", i, "state", snd[i], rcv[i], 20, "0.02", "", 0])
    with open(out / "beliefs.csv", "w", newline="") as fh:
        wr = csv.writer(fh)
        wr.writerow(["time_s", "robot", *(f"{p}_{c}" for p in "PIbs" for c in CLASSES), "anomaly"])
        for r in range(n):
            wr.writerow([f"{duration_s / 2 + r * 0.01:.4f}", r, 0.9, 0.05, 0.05, 0.9, 0.05, 0.05, 1, 0, 0, 1, 0, 0, 0])
    (out / "summary.json").write_text(json.dumps({"name": f"bench-{n}", "seed": 0, "robots": n, "duration_s": duration_s,
                                                  "arena_w_m": w, "arena_h_m": h, "t_gt_s": None}))
    (out / "scenario.yaml").write_text("name: bench\nnetwork: {radius_m: 0.8}\n")
    return out


def measure(page, duration_s: float, frames: int = 300) -> float:
    """Mean milliseconds of one redraw at a new time, over ``frames`` times spread over the run."""
    return page.evaluate(f"""(() => {{
        const v = window.syncsbcView, t0 = performance.now();
        for (let i = 0; i < {frames}; i++) v.setTime({duration_s} * i / {frames});
        return (performance.now() - t0) / {frames};
    }})()""")


def main() -> None:
    from playwright.sync_api import sync_playwright

    from syncsbc.report.view import write_view

    chromium = os.environ.get("CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        sys.exit("no Chromium found (apt-get install chromium, or set CHROMIUM)")
    duration = 300.0
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        results = {}
        for n in (8, 100):
            html = write_view(synthetic_run(Path(tmp) / f"r{n}", n, duration))
            page = browser.new_page(viewport={"width": 1400, "height": 950})
            page.goto(html.resolve().as_uri())
            page.wait_for_function("window.syncsbcView && window.syncsbcView.ready", timeout=120_000)
            load_ms = page.evaluate("syncsbcView.loadMs")
            results[n] = (measure(page, duration), load_ms, html.stat().st_size / 1e6)
            page.close()
        browser.close()
    for n, (ms, load_ms, mb) in results.items():
        print(f"{n:4d} robots x {duration:.0f} s: {ms:6.2f} ms per redraw, page loads in {load_ms:6.0f} ms, {mb:5.1f} MB")
    print(f"100 robots / 8 robots, redraw: {results[100][0] / results[8][0]:.2f}x")


if __name__ == "__main__":
    main()
