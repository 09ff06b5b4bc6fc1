"""Eight robots beaconing through the medium (one SimPy process each), 20% loss, 50 ms mean latency:
the journal, the deliver() calls, messages.csv and the summary all agree."""

from __future__ import annotations

import math

import numpy as np
import pytest

from syncsbc.measure.messages import summarize
from syncsbc.net.journal import REASONS, MessageJournal
from syncsbc.net.scripted import run_scripted
from syncsbc.scenario.network import NetworkConfig

W, H = 1.71, 1.42
GRID = np.array([[0.2 + 0.38 * (i % 4), 0.35 + 0.7 * (i // 4)] for i in range(8)])  # the authors' grid
CFG = NetworkConfig.model_validate({
    "radius_m": 0.8,
    "loss": {"model": "bernoulli", "p": 0.2},
    "latency": {"model": "exponential", "mean_s": 0.05},
})
DURATION_S, RATE_HZ = 60.0, 4.0


def circling(t):
    """Each robot circles its grid point (radius 0.15 m, 0.08 m/s): links come and go at the range edge."""
    phase = np.arange(8) * 0.7
    a = phase + (0.08 / 0.15) * t
    return GRID + 0.15 * np.column_stack([np.cos(a), np.sin(a)])


@pytest.mark.parametrize("scene", [GRID, circling], ids=["static", "moving"])
def test_eight_robot_beacons_journal_and_summary_agree(scene, tmp_path):
    run = run_scripted(CFG, scene, duration_s=DURATION_S, periodic_hz=RATE_HZ, seed=2)
    s = summarize(run.journal.columns(), DURATION_S, 8)
    rows = list(run.journal.rows())
    sends = [r for r in rows if r[1] == "send"]
    delivered = [r for r in rows if r[1] == "deliver"]
    dropped = [r for r in rows if r[1] == "drop"]

    # Every robot beaconed at 4 Hz from its own process.
    assert len(sends) == s["sent"] == 8 * int(DURATION_S * RATE_HZ)
    assert s["per_robot_per_s"]["sent"] == pytest.approx(RATE_HZ)
    # The journal, the deliver() calls and the summary count the same deliveries.
    assert len(delivered) == len(run.deliveries) == s["delivered"]
    assert [(r[0], r[5]) for r in delivered] == [(t, j) for t, j, _ in run.deliveries]
    assert s["dropped"] == {reason: sum(r[8] == reason for r in dropped) for reason in REASONS}
    assert s["copies"] == s["delivered"] + s["dropped_total"] == len(delivered) + len(dropped)
    assert s["bytes"]["sent"] == sum(r[6] for r in sends)
    # Only loss drops copies, at 20% within binomial bounds.
    assert set(r[8] for r in dropped) == {"loss"}
    n = s["copies"]
    assert abs(s["dropped"]["loss"] / n - 0.2) <= 4.5 * math.sqrt(0.16 / n)
    # Latency: exponential with mean 50 ms, one draw per transmission (FIFO adds a little).
    lat = np.array([r[7] for r in delivered])
    assert lat.min() >= 0 and s["latency_s"]["mean"] == pytest.approx(0.05, rel=0.1)
    assert s["latency_s"]["p50"] == pytest.approx(np.percentile(lat, 50))
    assert s["latency_s"]["p99"] == pytest.approx(np.percentile(lat, 99))
    # messages.csv says the same.
    back = MessageJournal.read_csv(run.journal.write_csv(tmp_path / "messages.csv"))
    assert summarize(back.columns(), DURATION_S, 8) == s


def test_the_moving_scene_really_changes_the_neighbourhoods():
    g0 = {tuple(e) for e in run_scripted(CFG, circling, duration_s=0.01).medium.graph(now=0).edges}
    edges = set()
    for t in np.linspace(0, 17, 12):
        run = run_scripted(CFG, lambda _t, t=t: circling(t), duration_s=0.01)
        edges |= {tuple(e) for e in run.medium.graph().edges} ^ g0
    assert edges
