"""Property tests of the medium (hypothesis). Each property is a checker returning its violations;
the tests at the bottom show every checker failing on a run that breaks it."""

from __future__ import annotations

import math
from collections import Counter, defaultdict

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from syncsbc.measure.messages import summarize
from syncsbc.net.journal import REASONS
from syncsbc.net.scripted import ScriptedRun, run_scripted
from syncsbc.scenario.faults import FaultsConfig
from syncsbc.scenario.network import NetworkConfig

EPS = 1e-9

# --------------------------------------------------------------------------- strategies

coord = st.floats(0.0, 2.0, allow_nan=False, width=64)


@st.composite
def scenes(draw, n_min=2, n_max=7, moving=None):
    """(n, positions) with positions an (n, 2) array or a function of time (constant velocity)."""
    n = draw(st.integers(n_min, n_max))
    p0 = np.array(draw(st.lists(st.tuples(coord, coord), min_size=n, max_size=n)), dtype=float)
    if moving is None:
        moving = draw(st.booleans())
    if not moving:
        return n, p0
    v = np.array(draw(st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3)), min_size=n, max_size=n)))
    return n, (lambda t: p0 + v * t)


def sends_for(n, max_size=25, t_max=1.5):
    return st.lists(st.tuples(st.floats(0.0, t_max), st.integers(0, n - 1)), min_size=1, max_size=max_size)


latencies = st.one_of(
    st.builds(lambda d, per: {"model": "constant", "delay_s": d, "per": per}, st.floats(0, 0.2), st.sampled_from(["transmission", "copy"])),
    st.builds(
        lambda a, b, per: {"model": "uniform", "low_s": min(a, b), "high_s": max(a, b), "per": per},
        st.floats(0, 0.2), st.floats(0, 0.2), st.sampled_from(["transmission", "copy"]),
    ),
    st.builds(
        lambda lo, extra, per: {"model": "exponential", "min_s": lo, "mean_s": lo + extra, "per": per},
        st.floats(0, 0.05), st.floats(0.001, 0.2), st.sampled_from(["transmission", "copy"]),
    ),
    st.builds(
        lambda lo, extra, sigma, per: {"model": "lognormal", "min_s": lo, "mean_s": lo + extra, "sigma": sigma, "per": per},
        st.floats(0, 0.05), st.floats(0.001, 0.2), st.floats(0.1, 1.5), st.sampled_from(["transmission", "copy"]),
    ),
    st.builds(
        lambda a, b, j: {"model": "per_link", "base_low_s": min(a, b), "base_high_s": max(a, b), "jitter_mean_s": j},
        st.floats(0, 0.1), st.floats(0, 0.1), st.one_of(st.just(0.0), st.floats(0.001, 0.05)),
    ),
)

losses = st.one_of(
    st.builds(lambda p: {"model": "bernoulli", "p": p}, st.floats(0, 1)),
    st.builds(lambda d, w: {"model": "logistic", "d50_m": d, "width_m": w}, st.floats(0.2, 1.5), st.floats(0.01, 0.3)),
    st.builds(
        lambda n, d, s: {"model": "log_distance", "exponent": n, "d50_m": d, "shadowing_std_db": s},
        st.floats(1.5, 4), st.floats(0.2, 1.5), st.floats(0, 8),
    ),
    st.builds(
        lambda a, b, g, bad: {"model": "gilbert_elliott", "p_good_to_bad": a, "p_bad_to_good": b, "loss_good": g, "loss_bad": bad},
        st.floats(0, 1), st.floats(0, 1), st.floats(0, 0.3), st.floats(0.3, 1),
    ),
)


@st.composite
def networks(draw, modes=("send", "delivery", "both"), loss=None, ordering=None, duplicate=None, capacity=False):
    cfg = {
        "radius_m": draw(st.floats(0.3, 1.5)),
        "range_check": draw(st.sampled_from(modes)),
        "latency": draw(latencies),
        "loss": draw(losses) if loss is None else loss,
        "ordering": draw(st.sampled_from(["fifo", "none"])) if ordering is None else ordering,
        "duplicate_p": draw(st.sampled_from([0.0, 0.3, 1.0])) if duplicate is None else duplicate,
    }
    if draw(st.booleans()):
        cfg["delivery_margin_m"] = draw(st.floats(0, 0.5))
    if capacity and draw(st.booleans()):
        cfg["capacity"] = {
            "bitrate_bps": draw(st.floats(500, 2e4)),
            "queue_limit": draw(st.one_of(st.none(), st.integers(0, 3))),
            "collisions": draw(st.booleans()),
        }
    if capacity and draw(st.booleans()):
        cfg["occlusion"] = {"robots": True}
    return NetworkConfig.model_validate(cfg)


@st.composite
def fault_sets(draw, n):
    robots = st.integers(0, n - 1)
    window = {"start_s": draw(st.floats(0, 1.0)), "duration_s": draw(st.one_of(st.none(), st.floats(0.05, 1.0)))}
    faults: dict = {}
    if draw(st.booleans()):
        members = draw(st.lists(robots, min_size=1, max_size=n - 1, unique=True))
        faults["partitions"] = [{"groups": [members], "direction": draw(st.sampled_from(["symmetric", "one_way"])), **window}]
    if draw(st.booleans()):
        faults["blackouts"] = [{"robots": draw(st.lists(robots, min_size=1, max_size=2, unique=True)), "start_s": draw(st.floats(0, 1)), "duration_s": 0.3}]
    if draw(st.booleans()):
        faults["isolate"] = [{"robot": draw(st.one_of(robots, st.just("random"))), "start_s": draw(st.floats(0, 1))}]
    if draw(st.booleans()):
        faults["crashes"] = [{"robot": draw(robots), "at_s": draw(st.floats(0, 1)), "restart_after_s": draw(st.one_of(st.none(), st.floats(0.05, 0.5)))}]
    return FaultsConfig.model_validate(faults)


# --------------------------------------------------------------------------- checkers


def in_range(run: ScriptedRun, cfg: NetworkConfig, sender: int, receiver: int, t: float) -> bool:
    """The medium's range test, computed independently: dx*dx + dy*dy <= r*r."""
    p = run.positions_at(t)
    r = cfg.radii_m(len(p))[sender]
    dx, dy = p[receiver] - p[sender]
    return dx * dx + dy * dy <= r * r


def rows(run: ScriptedRun) -> list[tuple]:
    return list(run.journal.rows())


def check_in_range(run: ScriptedRun, cfg: NetworkConfig, journal_rows=None) -> list[str]:
    """Every delivery went to a robot in range at the configured check time(s)."""
    bad = []
    for t, ev, mid, _, s, j, _, _, _, _ in journal_rows if journal_rows is not None else rows(run):
        if ev != "deliver":
            continue
        t_send = run.sent[mid][0]
        times = {"send": [t_send], "delivery": [t], "both": [t_send, t]}[cfg.range_check]
        if not all(in_range(run, cfg, s, j, when) for when in times):
            bad.append(f"msg {mid} delivered to {j} out of range")
    return bad


def check_support(run: ScriptedRun, cfg: NetworkConfig, journal_rows=None) -> list[str]:
    """Every delivery latency lies in the latency model's support."""
    lo, hi = cfg.latency.support_s()
    return [
        f"msg {mid} to {j}: latency {lat} outside [{lo}, {hi}]"
        for _, ev, mid, _, _, j, _, lat, _, _ in (journal_rows if journal_rows is not None else rows(run))
        if ev == "deliver" and not lo - EPS <= lat <= hi + EPS
    ]


def check_fifo(run: ScriptedRun) -> list[str]:
    """Original copies on each link arrive in send order (message ids increase)."""
    last: dict[tuple[int, int], int] = {}
    bad = []
    for _, ev, mid, _, s, j, _, _, _, dup in rows(run):
        if ev == "deliver" and not dup:
            if last.get((s, j), -1) > mid:
                bad.append(f"link {s}->{j}: msg {mid} after msg {last[(s, j)]}")
            last[(s, j)] = max(mid, last.get((s, j), -1))
    return bad


def check_no_duplicates(run: ScriptedRun) -> list[str]:
    """No (message, receiver) pair reaches the receiver twice."""
    seen = Counter((m.seq, r) for _, r, m in run.deliveries)
    return [f"msg seq {k[0]} reached {k[1]} {c} times" for k, c in seen.items() if c > 1]


def check_journal_matches_callbacks(run: ScriptedRun) -> list[str]:
    """The deliver rows (in order) are exactly the deliver() calls the medium made."""
    journal = [(t, j, mid) for t, ev, mid, _, _, j, _, _, _, _ in rows(run) if ev == "deliver"]
    called = [(t, r, m.seq) for t, r, m in run.deliveries]
    return [] if journal == called else [f"journal {journal[:5]}... != callbacks {called[:5]}..."]


def check_conservation(run: ScriptedRun, cfg: NetworkConfig, journal_rows=None) -> list[str]:
    """Per send: the original copies are exactly the robots in range at send time, each once."""
    copies: dict[int, list[int]] = defaultdict(list)
    for _, ev, mid, _, _, j, _, _, reason, dup in journal_rows if journal_rows is not None else rows(run):
        if ev != "send" and not dup:
            copies[mid].append(j)
            if ev == "drop" and reason not in REASONS:
                return [f"msg {mid}: unknown reason {reason}"]
    bad = []
    for mid, (t, s) in run.sent.items():
        n = len(run.positions_at(t))
        expect = sorted(j for j in range(n) if j != s and in_range(run, cfg, s, j, t))
        if sorted(copies.get(mid, [])) != expect:
            bad.append(f"msg {mid} from {s}: copies {sorted(copies.get(mid, []))} != in range {expect}")
    return bad


def check_summary(run: ScriptedRun, duration_s: float, summary=None) -> list[str]:
    """The summary's counters equal totals recounted from the journal's rows."""
    summary = summary if summary is not None else summarize(run.journal.columns(), duration_s, len(run.positions_at(0)))
    r = rows(run)
    orig = [x for x in r if x[1] != "send" and not x[9]]
    lat = [x[7] for x in orig if x[1] == "deliver"]
    expect = {
        "sent": sum(x[1] == "send" for x in r),
        "copies": len(orig),
        "delivered": len(lat),
        "dropped": {reason: sum(x[8] == reason for x in orig) for reason in REASONS},
        "bytes_sent": sum(x[6] for x in r if x[1] == "send"),
        "duplicates_delivered": sum(x[1] == "deliver" and x[9] == 1 for x in r),
        "p50": float(np.percentile(lat, 50)) if lat else None,
    }
    got = {
        "sent": summary["sent"],
        "copies": summary["copies"],
        "delivered": summary["delivered"],
        "dropped": summary["dropped"],
        "bytes_sent": summary["bytes"]["sent"],
        "duplicates_delivered": summary["duplicates"]["delivered"],
        "p50": summary["latency_s"]["p50"] if summary["latency_s"] else None,
    }
    bad = [f"{k}: summary {got[k]} != journal {expect[k]}" for k in expect if got[k] != expect[k]]
    if summary["delivered"] + summary["dropped_total"] != summary["copies"]:
        bad.append("delivered + dropped != copies")
    by_kind = sum(b["sent"] for b in summary["by_kind"].values())
    if by_kind != summary["sent"]:
        bad.append(f"by_kind sent {by_kind} != {summary['sent']}")
    return bad


def cut_pairs(faults: FaultsConfig, n: int) -> set[tuple[int, int]]:
    """(sender, receiver) pairs the (single) partition blocks, from its definition."""
    part = faults.partitions[0]
    group = [len(part.groups)] * n
    for g, members in enumerate(part.groups):
        for r in members:
            group[r] = g
    one_way = part.direction == "one_way"
    return {(s, j) for s in range(n) for j in range(n) if s != j and (group[s] < group[j] if one_way else group[s] != group[j])}


def check_partition(run: ScriptedRun, cfg: NetworkConfig, faults: FaultsConfig) -> list[str]:
    """Copies sent while the partition holds are dropped 'partition' exactly on the cut; others delivered."""
    n = len(run.positions_at(0))
    cut = cut_pairs(faults, n)
    part = faults.partitions[0]
    bad = []
    for _, ev, mid, _, s, j, _, _, reason, dup in rows(run):
        if ev == "send" or dup:
            continue
        t_send = run.sent[mid][0]
        blocked = (s, j) in cut and part.start_s <= t_send < part.end_s
        if blocked != (ev == "drop" and reason == "partition"):
            bad.append(f"msg {mid} {s}->{j} at {t_send}: {ev} {reason or ''} but cut={blocked}")
        if not blocked and ev != "deliver":
            bad.append(f"msg {mid} {s}->{j}: dropped ({reason}) off the cut")
    return bad


# --------------------------------------------------------------------------- properties


@given(st.data())
def test_deliveries_only_in_range_at_check_time(data):
    n, pos = data.draw(scenes())
    cfg = data.draw(networks())
    run = run_scripted(cfg, pos, data.draw(sends_for(n)), duration_s=3.0, seed=data.draw(st.integers(0, 99)))
    assert check_in_range(run, cfg) == []
    assert check_journal_matches_callbacks(run) == []


@given(st.data())
def test_latency_lies_in_the_models_support(data):
    n, pos = data.draw(scenes())
    cfg = data.draw(networks())
    run = run_scripted(cfg, pos, data.draw(sends_for(n)), duration_s=20.0, seed=data.draw(st.integers(0, 99)))
    assert check_support(run, cfg) == []


@given(st.data())
def test_loss_zero_delivers_every_in_range_copy_and_loss_one_none(data):
    n, pos = data.draw(scenes())
    sends = data.draw(sends_for(n))
    seed = data.draw(st.integers(0, 99))
    none_lost = data.draw(networks(modes=("send",), loss={"model": "bernoulli", "p": 0.0}, duplicate=0.0))
    run = run_scripted(none_lost, pos, sends, duration_s=20.0, seed=seed)
    assert check_conservation(run, none_lost) == []
    assert all(ev == "deliver" for _, ev, *_ in rows(run) if ev != "send")
    all_lost = none_lost.model_copy(update={"loss": NetworkConfig.model_validate({"loss": {"p": 1.0}}).loss})
    run = run_scripted(all_lost, pos, sends, duration_s=20.0, seed=seed)
    assert run.deliveries == []
    assert check_conservation(run, all_lost) == []
    assert all(reason == "loss" for _, ev, *_, reason, _ in rows(run) if ev != "send")


@given(st.floats(0.02, 0.98), st.integers(0, 999))
def test_observed_loss_rate_within_binomial_bounds(p, seed):
    pos = np.random.default_rng(seed).uniform(0, 0.5, (8, 2))  # everyone hears everyone
    cfg = NetworkConfig.model_validate({"loss": {"model": "bernoulli", "p": p}})
    run = run_scripted(cfg, pos, [(0.001 * k, k % 8) for k in range(250)], duration_s=2.0, seed=seed)
    copies = [ev for _, ev, *_ in rows(run) if ev != "send"]
    lost = sum(ev == "drop" for ev in copies)
    n = len(copies)
    assert n == 250 * 7
    assert abs(lost / n - p) <= 4.5 * math.sqrt(p * (1 - p) / n)


@given(st.data())
def test_fifo_holds_when_set(data):
    n, pos = data.draw(scenes())
    cfg = data.draw(networks(ordering="fifo"))
    run = run_scripted(cfg, pos, data.draw(sends_for(n, max_size=40, t_max=0.3)), duration_s=20.0, seed=data.draw(st.integers(0, 99)))
    assert check_fifo(run) == []


@given(st.data())
def test_nothing_delivered_twice_unless_duplication_is_on(data):
    n, pos = data.draw(scenes())
    sends = data.draw(sends_for(n))
    seed = data.draw(st.integers(0, 99))
    cfg = data.draw(networks(duplicate=0.0))
    run = run_scripted(cfg, pos, sends, duration_s=20.0, seed=seed)
    assert check_no_duplicates(run) == []
    always = cfg.model_copy(update={"duplicate_p": 1.0, "range_check": "send"})
    run = run_scripted(always, pos, sends, duration_s=20.0, seed=seed)
    counts = Counter((m.seq, r) for _, r, m in run.deliveries)
    assert set(counts.values()) <= {2}


@given(st.data())
def test_partition_blocks_exactly_the_cut_in_its_direction(data):
    n, pos = data.draw(scenes(n_min=3, moving=False))
    members = data.draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=n - 1, unique=True))
    rest = [r for r in range(n) if r not in members]
    groups = data.draw(st.sampled_from([[members], [members, rest], [rest, members]]))
    faults = FaultsConfig.model_validate({
        "partitions": [{
            "groups": groups,
            "direction": data.draw(st.sampled_from(["symmetric", "one_way"])),
            "start_s": data.draw(st.floats(0, 1)),
            "duration_s": data.draw(st.one_of(st.none(), st.floats(0.05, 1))),
        }]
    })
    cfg = NetworkConfig.model_validate({"radius_m": 5.0, "latency": data.draw(latencies)})
    run = run_scripted(cfg, pos, data.draw(sends_for(n, max_size=30, t_max=2.0)), duration_s=20.0, faults=faults)
    assert check_partition(run, cfg, faults) == []


@given(st.data())
def test_summary_counters_equal_the_journals_totals(data):
    n, pos = data.draw(scenes(n_min=3))
    cfg = data.draw(networks(capacity=True))
    faults = data.draw(fault_sets(n))
    run = run_scripted(cfg, pos, data.draw(sends_for(n)), duration_s=5.0, faults=faults, seed=data.draw(st.integers(0, 99)))
    assert check_summary(run, 5.0) == []


@given(st.data())
def test_conservation_copies_in_range_are_delivered_or_dropped_once(data):
    n, pos = data.draw(scenes(n_min=3))
    cfg = data.draw(networks(modes=("send", "both"), capacity=True))
    faults = data.draw(fault_sets(n))
    run = run_scripted(cfg, pos, data.draw(sends_for(n)), duration_s=20.0, faults=faults, seed=data.draw(st.integers(0, 99)))
    assert check_conservation(run, cfg) == []


@given(st.data())
def test_conservation_with_range_judged_at_delivery(data):
    """Static scene: in range at delivery = in range at send, so the copies are known in advance."""
    n, pos = data.draw(scenes(n_min=3, moving=False))
    cfg = data.draw(networks(modes=("delivery",), capacity=True))
    faults = data.draw(fault_sets(n))
    run = run_scripted(cfg, pos, data.draw(sends_for(n)), duration_s=20.0, faults=faults)
    assert check_conservation(run, cfg) == []


# --------------------------------------------------------------------------- the checkers can fail


def _line(n=3, spacing=0.5):
    return [[spacing * i, 0.0] for i in range(n)]


def test_in_range_checker_catches_a_delivery_out_of_range():
    cfg = NetworkConfig.model_validate({"radius_m": 0.6})
    run = run_scripted(cfg, _line(), [(0.0, 0)], duration_s=1.0)
    r = rows(run)
    assert check_in_range(run, cfg, r) == []
    forged = r + [(0.02, "deliver", 0, "beacon", 0, 2, 12, 0.02, None, 0)]  # robot 2 is 1.0 m away
    assert check_in_range(run, cfg, forged)


def test_moving_receiver_leaving_range_is_caught_by_the_checker_under_send_only_judgement():
    """With range judged at send only, a receiver that left during flight still gets it: the delivery-time
    checker flags it, the send-time checker does not."""
    cfg = NetworkConfig.model_validate({"radius_m": 0.6, "latency": {"delay_s": 1.0}})
    run = run_scripted(cfg, lambda t: np.array([[0.0, 0.0], [0.5 + t, 0.0]]), [(0.0, 0)], duration_s=3.0)
    assert [r for _, r, _ in run.deliveries] == [1]
    assert check_in_range(run, cfg) == []
    assert check_in_range(run, cfg.model_copy(update={"range_check": "delivery"}))


def test_support_checker_catches_a_latency_outside():
    cfg = NetworkConfig.model_validate({"latency": {"model": "uniform", "low_s": 0.01, "high_s": 0.02}})
    run = run_scripted(cfg, _line(2), [(0.0, 0)], duration_s=1.0)
    r = rows(run)
    assert check_support(run, cfg, r) == []
    assert check_support(run, cfg, [x[:7] + (0.5,) + x[8:] if x[1] == "deliver" else x for x in r])


def test_fifo_checker_catches_reordering_when_ordering_is_none():
    cfg = NetworkConfig.model_validate({"ordering": "none", "latency": {"model": "exponential", "mean_s": 0.5}})
    run = run_scripted(cfg, _line(2), [(0.01 * k, 0) for k in range(50)], duration_s=30.0)
    assert check_fifo(run)
    fifo = run_scripted(cfg.model_copy(update={"ordering": "fifo"}), _line(2), [(0.01 * k, 0) for k in range(50)], duration_s=30.0)
    assert check_fifo(fifo) == []


def test_duplicate_checker_catches_duplication():
    cfg = NetworkConfig.model_validate({"duplicate_p": 0.5})
    run = run_scripted(cfg, _line(3), [(0.01 * k, k % 3) for k in range(30)], duration_s=5.0)
    assert check_no_duplicates(run)


def test_conservation_checker_catches_a_missing_or_extra_copy():
    cfg = NetworkConfig.model_validate({"radius_m": 0.6, "loss": {"p": 0.5}})
    run = run_scripted(cfg, _line(), [(0.0, 1), (0.1, 0)], duration_s=1.0)
    r = rows(run)
    assert check_conservation(run, cfg, r) == []
    assert check_conservation(run, cfg, [x for x in r if not (x[1] != "send" and x[5] == 2)])
    assert check_conservation(run, cfg, r + [(0.2, "drop", 1, "beacon", 0, 2, 12, None, "loss", 0)])


def test_partition_checker_catches_a_partition_that_is_ignored():
    faults = FaultsConfig.model_validate({"partitions": [{"groups": [[0]]}]})
    cfg = NetworkConfig.model_validate({"radius_m": 5.0})
    ignored = run_scripted(cfg, _line(), [(0.0, 0), (0.0, 1)], duration_s=1.0)  # run without the fault
    assert check_partition(ignored, cfg, faults)


def test_summary_checker_catches_a_wrong_counter():
    cfg = NetworkConfig.model_validate({"loss": {"p": 0.3}})
    run = run_scripted(cfg, _line(), [(0.01 * k, k % 3) for k in range(20)], duration_s=1.0)
    summary = summarize(run.journal.columns(), 1.0, 3)
    assert check_summary(run, 1.0, summary) == []
    summary["dropped"] = {**summary["dropped"], "loss": summary["dropped"]["loss"] + 1}
    assert check_summary(run, 1.0, summary)
