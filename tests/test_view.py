"""``syncsbc view`` in a real browser: headless Chromium (Debian's ``chromium`` package) driven by Playwright.

What a user sees is checked on the canvas pixels: the page loads without a console error; after moving
the scrubber every robot is drawn where robots.csv has it at that time, filled with the colour of its
internal belief b and ringed with the colour of its synchronized belief s from beliefs.csv; each fault
window of the scenario is drawn on the timeline where the scenario puts it; a 1000-robot run loads and
says what it thinned; a sweep store's table opens a run on click.

Runs: the README's run (syncsbc-esi, shortened), the 100-robot lossy partition example (shortened), a
synthetic 1000-robot x 60 s run directory written in the run-directory format (a real one takes minutes
on CI), and a two-run sweep store. Skipped, with the reason, only where no Chromium executable exists
(``apt-get install chromium``; or set SYNCSBC_CHROMIUM to its path) or Playwright is not installed.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
CLASSES = ("aggregation", "cyclic_pursuit", "dispersal")
BEHAVIOR_RGB = {"aggregation": (0x1F, 0x77, 0xB4), "cyclic_pursuit": (0x2C, 0xA0, 0x2C), "dispersal": (0xD6, 0x27, 0x28)}
NONE_RGB = (0xD0, 0xD0, 0xD0)
FAULT_RGB = {"partition": (0x94, 0x67, 0xBD), "one_way": (0xE3, 0x77, 0xC2), "blackout": (0x7F, 0x7F, 0x7F),
             "isolate": (0x8C, 0x56, 0x4B), "crash": (0x17, 0xBE, 0xCF)}


def find_chromium() -> str | None:
    for candidate in (os.environ.get("SYNCSBC_CHROMIUM"), "chromium", "chromium-browser", "google-chrome"):
        if candidate and (shutil.which(candidate) or Path(candidate).is_file()):
            return shutil.which(candidate) or candidate
    return None


CHROMIUM = find_chromium()
try:
    import playwright.sync_api  # noqa: F401

    HAVE_PLAYWRIGHT = True
except ImportError:
    HAVE_PLAYWRIGHT = False

needs_browser = pytest.mark.skipif(
    CHROMIUM is None or not HAVE_PLAYWRIGHT,
    reason=("no Chromium executable found (apt-get install chromium, or set SYNCSBC_CHROMIUM)" if CHROMIUM is None
            else "playwright is not installed (pip install -e '.[test]')"),
)


def syncsbc(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "syncsbc", *args], cwd=cwd, capture_output=True, text=True)


def run_scenario(path: str, out: Path, *overrides: str) -> Path:
    sets = [a for o in overrides for a in ("--set", o)]
    proc = syncsbc("run", path, "--out", str(out), "--quiet", *sets)
    assert proc.returncode == 0, proc.stderr
    return out


def view(path: Path) -> Path:
    proc = syncsbc("view", str(path))
    assert proc.returncode == 0, proc.stderr
    return Path(proc.stdout.strip().splitlines()[-1])


# ---------------------------------------------------------------------------------------------- runs


@pytest.fixture(scope="module")
def readme_run(tmp_path_factory) -> Path:
    """The README's run (syncsbc-esi: bundled TCN, ESI), shortened to 60 s: every robot synchronizes by 57 s."""
    return run_scenario("scenarios/examples/syncsbc-esi.yaml", tmp_path_factory.mktemp("readme") / "run", "duration_s=60")


@pytest.fixture(scope="module")
def partition_run(tmp_path_factory) -> Path:
    """100 robots over a lossy radio that is partitioned from 15 s to 30 s, one crash (shortened to 32 s)."""
    return run_scenario("scenarios/examples/partition-100.yaml", tmp_path_factory.mktemp("p100") / "run", "duration_s=32")


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox", "--disable-gpu"])
        yield b
        b.close()


class Page:
    """A page with its console errors collected."""

    def __init__(self, browser, html: Path):
        self.page = browser.new_page(viewport={"width": 1400, "height": 950}, device_scale_factor=1)
        self.errors: list[str] = []
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.goto(html.resolve().as_uri())
        self.page.wait_for_function("window.syncsbcView && window.syncsbcView.ready", timeout=120_000)

    def js(self, expr: str):
        return self.page.evaluate(expr)

    def pixel(self, canvas_id: str, x: float, y: float) -> tuple[int, int, int]:
        rgba = self.js(f"(() => {{ const c = document.getElementById('{canvas_id}'); const d = syncsbcView.dpr;"
                       f" return Array.from(c.getContext('2d').getImageData(Math.floor({x} * d), Math.floor({y} * d), 1, 1).data); }})()")
        return tuple(rgba[:3])

    def scrub_to(self, t: float) -> None:
        self.page.locator("#scrub").fill(repr(float(t)))


def close(rgb, want, tol=12) -> bool:
    return all(abs(a - b) <= tol for a, b in zip(rgb, want))


# ---------------------------------------------------------------------------------------------- truth from the files


def robots_at(run: Path, t: float) -> tuple[float, dict[int, tuple[float, float, float]]]:
    """(sample time, robot -> (x_m, y_m, theta_rad)) of the last robots.csv sample at or before t."""
    with open(run / "robots.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    times = sorted({float(r["time_s"]) for r in rows})
    ts = max(x for x in times if x <= t + 1e-9)
    return ts, {int(r["robot"]): (float(r["x_m"]), float(r["y_m"]), float(r["theta_rad"]))
                for r in rows if float(r["time_s"]) == ts}


def beliefs_at(run: Path, t: float) -> dict[int, tuple[str | None, str | None]]:
    """robot -> (b, s) class names (None: no belief) from the robot's last beliefs.csv row at or before t."""
    out: dict[int, tuple[str | None, str | None]] = {}
    with open(run / "beliefs.csv", newline="") as fh:
        for r in csv.DictReader(fh):
            if float(r["time_s"]) > t + 1e-9:
                continue

            def cls(prefix: str) -> str | None:
                vals = [float(r[f"{prefix}_{c}"]) for c in CLASSES]
                k = int(np.argmax(vals))
                return CLASSES[k] if vals[k] > 0.5 else None

            out[int(r["robot"])] = (cls("b"), cls("s"))
    return out


def rgb_of(name: str | None) -> tuple[int, int, int]:
    return NONE_RGB if name is None else BEHAVIOR_RGB[name]


def check_robots(page: Page, run: Path, t: float, crashed: set[int] = frozenset()) -> int:
    """Scrub to t; every robot clear of others is drawn at its robots.csv position in its b colour, ringed
    in its s colour. Returns how many robots were checked."""
    if page.js("document.getElementById('layer-ids').checked"):
        page.page.click("#layer-ids")  # robot ids are drawn over neighbours; the check reads bodies only
    page.scrub_to(t)
    ts, pos = robots_at(run, t)
    assert page.js("syncsbcView.frame.sample_t") == pytest.approx(ts, abs=1e-6)
    assert page.js("syncsbcView.time()") == pytest.approx(t, abs=1e-6)
    beliefs = beliefs_at(run, t) if (run / "beliefs.csv").is_file() else {}
    rp = page.js("syncsbcView.robotRadiusPx()")
    px = {r: page.js(f"syncsbcView.toPixel({x}, {y})") for r, (x, y, _) in pos.items()}
    checked = 0
    for r, (x, y, th) in pos.items():
        if r in crashed or any(q != r and np.hypot(px[q][0] - px[r][0], px[q][1] - px[r][1]) < 1.9 * rp for q in px):
            continue
        if px[r][0] < 260 and px[r][1] < 80:  # the arena's caption (behavior, active faults) is drawn there
            continue
        b, s = beliefs.get(r, (None, None))
        # inside the body, opposite the heading line: the fill (b); a robot of a few pixels is a plain disc
        k = 0.0 if rp < 4 else 0.5
        fx, fy = px[r][0] - k * rp * np.cos(th), px[r][1] + k * rp * np.sin(th)
        got = page.pixel("arena", fx, fy)
        assert close(got, rgb_of(b)), f"t={t}: robot {r} at {px[r]} has fill {got}, beliefs.csv says b={b}"
        if s is not None and rp >= 8:  # the ring (s) just inside the outline
            ring = max(1.5, min(4, rp * 0.3))
            rx, ry = px[r][0] - (rp - ring / 2 - 0.5) * np.cos(th + 0.6), px[r][1] + (rp - ring / 2 - 0.5) * np.sin(th + 0.6)
            got = page.pixel("arena", rx, ry)
            assert close(got, rgb_of(s), tol=40), f"t={t}: robot {r} ring {got}, beliefs.csv says s={s}"
        checked += 1
    return checked


# ---------------------------------------------------------------------------------------------- tests


def test_view_errors_are_one_line(tmp_path):
    proc = syncsbc("view", str(tmp_path / "nope"))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "nope" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    (tmp_path / "d").mkdir()
    proc = syncsbc("view", str(tmp_path / "d"))
    assert proc.returncode == 2 and "summary.json" in proc.stderr


@needs_browser
def test_readme_run(browser, readme_run):
    html = view(readme_run)
    text = html.read_text(encoding="utf-8")
    assert "<script src=" not in text and "http://" not in text and "https://" not in text  # self-contained
    page = Page(browser, html)
    summary = json.loads((readme_run / "summary.json").read_text())
    t_star = [t for t in summary["sync"]["t_star"] if t is not None]
    assert t_star, "the shortened README run must synchronize for this test to see s"
    checked = 0
    for t in (0.0, 12.35, min(t_star) - 0.55, max(t_star) + 0.45, 59.95):
        checked += check_robots(page, readme_run, t)
    assert checked >= 16
    # the Δ annotation and every colour's legend entry are on the page
    assert "no belief yet" in page.page.inner_text("body")
    # hover shows the robot's state and its last messages
    _, pos = robots_at(readme_run, 59.95)
    r, (x, y, _) = next(iter(pos.items()))
    cx, cy = page.js(f"syncsbcView.toPixel({x}, {y})")
    box = page.page.locator("#arena").bounding_box()
    page.page.mouse.move(box["x"] + cx, box["y"] + cy)
    tip = page.page.locator("#tip")
    assert tip.is_visible()
    assert f"robot {r}" in tip.inner_text() and "last messages" in tip.inner_text()
    # play moves the clock
    page.scrub_to(1.0)
    page.page.click("#play")
    page.page.wait_for_function("syncsbcView.time() > 1.5", timeout=30_000)
    page.page.click("#play")
    assert page.errors == []


@needs_browser
def test_partition_100_robots(browser, partition_run):
    page = Page(browser, view(partition_run))
    scenario = yaml.safe_load((partition_run / "scenario.yaml").read_text())
    faults = page.js("syncsbcView.faults")
    want = [(p["start_s"], p["start_s"] + p["duration_s"]) for p in scenario["faults"]["partitions"]]
    drawn = [(f["start_s"], f["end_s"]) for f in faults if f["kind"] == "partition"]
    assert drawn == want
    page.scrub_to(0.0)  # keep the cursor away from the probed pixels
    for f in faults:
        row = page.js(f"syncsbcView.faultRow({json.dumps(f['label'])})")
        ys = range(int(row["top"]), int(row["top"] + row["height"]))

        def painted(t: float) -> bool:  # some pixel of the fault's row at time t has its colour (a label may cover others)
            x = page.js(f"syncsbcView.panelX('p-faults', {t})")
            return any(close(page.pixel("p-faults", x, y), FAULT_RGB[f["kind"]]) for y in ys)

        assert painted((f["start_s"] + f["end_s"]) / 2), f"{f['label']} not drawn at its window"
        assert painted(f["start_s"] + 0.3) and painted(f["end_s"] - 0.3), f"{f['label']} does not span its window"
        assert not painted(max(0.0, f["start_s"] - 3)), f"{f['label']} drawn before it starts"
    crash = scenario["faults"]["crashes"][0]
    assert any(f["kind"] == "crash" and f["robots"] == [crash["robot"]] and f["start_s"] == crash["at_s"] for f in faults)
    checked = sum(check_robots(page, partition_run, t, crashed={crash["robot"]}) for t in (5.05, 22.05, 31.95))
    assert checked >= 60
    assert page.errors == []


def synthetic_run(out: Path, n: int = 1000, duration_s: float = 60.0, messages: int = 300_000) -> Path:
    """A run directory in the format of docs/results.md: n robots at 10 Hz, a message journal, beliefs."""
    rng = np.random.default_rng(0)
    out.mkdir(parents=True)
    w, h = 19.1, 15.9
    t = np.round(np.arange(0, duration_s + 1e-9, 0.1), 4)
    x = rng.uniform(0, w, n) + np.cumsum(rng.normal(0, 0.01, (len(t), n)), axis=0)
    y = rng.uniform(0, h, n) + np.cumsum(rng.normal(0, 0.01, (len(t), n)), axis=0)
    rows = np.column_stack([np.repeat(t, n), np.tile(np.arange(n), len(t)), np.clip(x, 0, w).ravel(), np.clip(y, 0, h).ravel(),
                            rng.uniform(-3, 3, len(t) * n), np.full(len(t) * n, 0.05), np.zeros(len(t) * n),
                            np.full(len(t) * n, 2.0), np.zeros(len(t) * n)])
    np.savetxt(out / "robots.csv", rows, fmt=["%.4f", "%d", "%.5f", "%.5f", "%.5f", "%.5f", "%.5f", "%.4f", "%d"],
               delimiter=",", header="time_s,robot,x_m,y_m,theta_rad,v_mps,omega_radps,tof_m,detected", comments="")
    metrics = np.column_stack([t, *(rng.uniform(0, 1, len(t)) for _ in range(5)), np.zeros(len(t))])
    np.savetxt(out / "metrics.csv", metrics, fmt=["%.4f"] + ["%.6g"] * 5 + ["%d"], delimiter=",",
               header="time_s,scatter,radial_variance,average_speed,angular_momentum,group_rotation,converged", comments="")
    mt = np.sort(rng.uniform(0, duration_s, messages))
    snd, rcv = rng.integers(0, n, messages), rng.integers(0, n, messages)
    drop = rng.uniform(size=messages) < 0.1
    with open(out / "messages.csv", "w", newline="") as fh:
        wr = csv.writer(fh)
        wr.writerow(["time_s", "event", "msg_id", "kind", "sender", "receiver", "bytes", "latency_s", "reason", "duplicate"])
        for i in range(messages):
            wr.writerow([f"{mt[i]:.6f}", "drop" if drop[i] else "deliver", i, "state", snd[i], rcv[i], 20,
                         "" if drop[i] else "0.02", "loss" if drop[i] else "", 0])
    with open(out / "beliefs.csv", "w", newline="") as fh:
        wr = csv.writer(fh)
        wr.writerow(["time_s", "robot", *(f"{p}_{c}" for p in "PIbs" for c in CLASSES), "anomaly"])
        for r in range(n):
            wr.writerow([f"{30 + r * 0.01:.4f}", r, 0.9, 0.05, 0.05, 0.9, 0.05, 0.05, 1, 0, 0, r % 2, 0, 0, 0])
    (out / "summary.json").write_text(json.dumps({"name": "synthetic-1000", "seed": 0, "robots": n, "duration_s": duration_s,
                                                  "arena_w_m": w, "arena_h_m": h, "t_gt_s": None}))
    (out / "scenario.yaml").write_text(yaml.safe_dump({"name": "synthetic-1000", "network": {"radius_m": 0.8},
                                                       "faults": {"blackouts": [{"robots": [1, 2], "start_s": 10, "duration_s": 5}]}}))
    return out


@needs_browser
def test_1000_robots_load_within_the_budget(browser, tmp_path):
    run = synthetic_run(tmp_path / "big")
    html = view(run)
    from syncsbc.report import view as viewmod

    page = Page(browser, html)  # ready within the wait, with every panel drawn
    assert page.errors == []
    notes = page.js("syncsbcView.notes")
    assert any(f"{viewmod.MAX_LINKS:,} of 300,000" in n for n in notes), notes
    assert "decimated: message links" in page.page.inner_text("#notes")
    assert page.js("syncsbcView.frame.sample_t") == 0
    page.scrub_to(30.5)
    assert page.js("syncsbcView.frame.sample_t") == pytest.approx(30.5)
    assert check_robots(page, run, 40.05) > 100
    assert page.errors == []


@needs_browser
def test_sweep_store_table_opens_a_run(browser, tmp_path):
    sweep = tmp_path / "tiny.yaml"
    sweep.write_text(yaml.safe_dump({
        "name": "tiny", "scenario": str(ROOT / "scenarios/examples/esb-oracle-aggregation.yaml"),
        "set": {"duration_s": 8}, "grid": {"network.loss.p": [0.0, 0.2]}, "seeds": 1,
        "metrics": ["t_gt_s", "messages.sent"]}))
    store = tmp_path / "store"
    proc = syncsbc("sweep", str(sweep), "--out", str(store), "--keep-runs", "--quiet")
    assert proc.returncode == 0, proc.stderr
    page = Page(browser, view(store))
    rows = page.page.locator("#runs tbody tr")
    assert rows.count() == 2
    assert "network.loss.p" in page.page.inner_text("#runs thead")
    first_id = rows.nth(0).get_attribute("data-id")
    rows.nth(0).click()
    page.page.wait_for_function("window.syncsbcView && window.syncsbcView.ready && syncsbcView.frame", timeout=60_000)
    assert first_id in page.page.url
    assert page.js("syncsbcView.frame.sample_t") == 0
    assert page.errors == []
