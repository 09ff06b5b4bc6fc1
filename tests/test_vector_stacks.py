"""The array-backed stacks (syncsbc.protocols.vector) equal the per-robot ones.

Random traces (hypothesis) drive both implementations of SampleHold, PureSH, ESB, ESI, Averaging,
EntropyFusion and NeighbourVariance through the same harness - predictions, deliveries over a changing graph with loss, delay (reordering) and
duplicates, late boots, clock offsets and drift, crashes and restarts with and without state - and
every event each robot handled must give the same actions (messages, timers, beliefs) at the same
local times and the same view afterwards, float for float. Plus the neighbour table alone against
``NeighbourTable``, the ||x||^2 the bank computes against the per-robot ``d @ d``, the periodic rules
alone against theirs on random inputs, and the simulator's choice of implementation.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from syncsbc.net.faults import CrashEvent
from syncsbc.pipeline.build import MAX_BANK_BYTES, stack_factory
from syncsbc.protocols import ESB, PredictionReady, Started, make_stack
from syncsbc.protocols.neighbours import NeighbourTable
from syncsbc.protocols.vector import StackBank, VectorESB, bank_bytes, vector_factory
from syncsbc.protocols.trigger import self_disagreement
from syncsbc.protocols.belief.averaging import AveragingBelief
from syncsbc.protocols.belief.entropy import EntropyFusionBelief
from syncsbc.protocols.belief.variance import NeighbourVarianceBelief
from syncsbc.protocols.vector.bank import BankTable, squared_distance, sum_squares, total_disagreement
from syncsbc.protocols.vector.periodic import BankAveragingBelief, BankEntropyBelief, BankVarianceBelief
from syncsbc.testing import Harness
from syncsbc.testing.graphs import ScriptedGraph, StaticGraph
from syncsbc.testing.network import GraphNetwork

M = 3
SAMPLE_HOLD = ("sample_hold", "pure_sh", "esb", "esi")
PERIODIC = ("averaging", "entropy", "variance")
STACKS = SAMPLE_HOLD + PERIODIC


def exact(x) -> str:
    """``repr(x)`` with every array float written in its shortest round-trip form: equal strings mean
    equal values bit for bit (floats, -0.0 included), types and array dtypes (bool, int, float) alike."""
    with np.printoptions(floatmode="unique", threshold=sys.maxsize):
        return repr(x)


class CrashingNetwork(GraphNetwork):
    """A graph network that also crashes and restarts robots (the harness applies its events)."""

    def __init__(self, graph, crash_events, **kw):
        super().__init__(graph, **kw)
        self.crash_events = list(crash_events)

    def set_crashed(self, robot: int, crashed: bool) -> None:
        pass  # a crashed host hears nothing and sends nothing


def predictions(seed: int, n_classes: int, switch_s: float):
    """Seeded probability vectors: peaked on class 1, then class 2 from ``switch_s``, sometimes none."""

    def predict(robot: int, t: float):
        rng = np.random.default_rng([seed, robot, int(round(t * 1000))])
        if rng.random() < 0.1:
            return None
        logits = 0.6 * rng.standard_normal(n_classes)
        logits[1 if t < switch_s else 2] += 2.5 * rng.random()
        e = np.exp(logits - logits.max())
        return e / e.sum()

    return predict


def run_trace(factory, spec: dict) -> list:
    """Every event every robot handled (robot, local t, event, actions, view after), in order, exactly."""
    n = spec["n"]
    log: list = []

    def observe(robot, local, event, actions, before, after):
        log.append(exact((robot, local, event, actions, after)))  # local: global time through the clock

    net = CrashingNetwork(spec["graph"], spec["crashes"], loss=spec["loss"], jitter_s=spec["jitter_s"],
                          delay_s=0.002, duplicate=spec["duplicate"], seed=spec["seed"])
    h = Harness([factory(i) for i in range(n)], net, predictions=predictions(spec["seed"], M, spec["switch_s"]),
                prediction_period_s=spec["period_s"], start_s=spec["start_s"], clock_offset_s=spec["offset_s"],
                clock_drift_ppm=spec["drift_ppm"], factory=factory, observer=observe)
    trace = h.run(spec["until_s"])
    log.append(exact([v for v in trace.views]))
    return log


def draw_swarm(draw) -> tuple[int, list, list]:
    """A random trace's robots (2-5), graph spans (one graph, or a second one from 3-9 s on, so that some
    neighbours fall silent and expire) and crashes (up to two robots down and back, with or without state)."""
    n = draw(st.integers(2, 5))
    pairs = [(a, b) for a in range(n) for b in range(a + 1, n)]
    edges = st.lists(st.sampled_from(pairs), max_size=len(pairs), unique=True)
    spans = [(0.0, StaticGraph(n, tuple(draw(edges))))]
    if draw(st.booleans()):
        spans.append((draw(st.floats(3.0, 9.0)), StaticGraph(n, tuple(draw(edges)))))
    crashes = []
    for robot in draw(st.lists(st.integers(0, n - 1), max_size=2, unique=True)):
        down = draw(st.floats(2.0, 8.0))
        crashes.append(CrashEvent(down, robot, True, False))
        crashes.append(CrashEvent(down + draw(st.floats(0.1, 4.0)), robot, False, draw(st.booleans())))
    crashes.sort(key=lambda ev: ev.time_s)
    return n, spans, crashes


def trace_spec(draw, stack: str, components: dict, n: int, spans: list, crashes: list) -> dict:
    """The spec ``run_trace`` replays: the stack and its components on the swarm, with random loss,
    reordering delays, duplicates, predictions, late boots, clock offsets and drift."""
    return {
        "stack": stack,
        "components": components,
        "n": n,
        "graph": ScriptedGraph(tuple(spans)),
        "crashes": crashes,
        "loss": draw(st.sampled_from([0.0, 0.2, 0.5])),
        "jitter_s": draw(st.sampled_from([0.0, 0.05, 0.4])),
        "duplicate": draw(st.sampled_from([0.0, 0.2])),
        "seed": draw(st.integers(0, 2**16)),
        "switch_s": draw(st.floats(4.0, 10.0)),
        "period_s": draw(st.sampled_from([0.5, 1.4, 0.37])),
        "start_s": draw(st.lists(st.floats(0.0, 4.0), min_size=n, max_size=n)),
        "offset_s": draw(st.lists(st.floats(-1.0, 1.0), min_size=n, max_size=n)),
        "drift_ppm": draw(st.lists(st.sampled_from([0.0, 50.0, -200.0]), min_size=n, max_size=n)),
        "until_s": 12.0,
    }


@st.composite
def specs(draw):
    n, spans, crashes = draw_swarm(draw)
    stack = draw(st.sampled_from(STACKS))
    components = {
        "consensus": {"step_s": draw(st.sampled_from([0.5, 0.3])),
                      "neighbour_ttl_s": draw(st.sampled_from([3.0, 1.0, 0.7]))},
        "smoothing": {"init": draw(st.sampled_from(["zero", "first"])),
                      "ramp_steps": draw(st.sampled_from([150, 5, 0]))},
        "belief": {"hyst": draw(st.integers(1, 5))},
    }
    if stack in SAMPLE_HOLD:
        components["trigger"] = {"sigma": draw(st.sampled_from([0.02211, 0.0, 0.5])),
                                 "min_interval_s": draw(st.sampled_from([0.0, 0.0, 1.2]))}
        components["belief"]["tau"] = draw(st.sampled_from([0.616, 0.45]))
    elif stack == "variance":
        components["belief"].update(on=draw(st.sampled_from([0.5, 0.35])), max_d=draw(st.sampled_from([0.2, 0.02, 1.0])))
    else:  # averaging, entropy: thresholds the runs cross both ways
        components["belief"].update(on=draw(st.sampled_from([0.5, 0.6, 0.4])), off=draw(st.sampled_from([0.3, 0.2])))
    return trace_spec(draw, stack, components, n, spans, crashes)


@settings(max_examples=40, deadline=None)
@given(specs())
def test_random_traces_are_identical(spec):
    config = {"stack": spec["stack"], **spec["components"]}
    per_robot = run_trace(lambda robot: make_stack(config, robot, M), spec)
    vector = run_trace(vector_factory(config, spec["n"], M), spec)
    assert len(vector) == len(per_robot)
    for i, (a, b) in enumerate(zip(per_robot, vector)):
        assert a == b, f"event {i} of {len(per_robot)} differs"


def busy_swarm(n: int = 8) -> dict:
    """A fixed dense trace: n robots all in range of each other until 11 s, then a chain; two crashes (one
    restart keeping state), 20% loss, reordering delays, 10% duplicates, staggered boots, offset and
    drifting clocks, 16 s."""
    return {
        "n": n, "graph": ScriptedGraph(((0.0, StaticGraph(n, tuple((a, b) for a in range(n) for b in range(a + 1, n)))),
                                        (11.0, StaticGraph(n, tuple((i, i + 1) for i in range(n - 1)))))),
        "crashes": [CrashEvent(5.0, 2, True, False), CrashEvent(7.0, 2, False, False),
                    CrashEvent(9.0, 5, True, False), CrashEvent(9.4, 5, False, True)],
        "loss": 0.2, "jitter_s": 0.1, "duplicate": 0.1, "seed": 3, "switch_s": 10.0, "period_s": 0.5,
        "start_s": [0.07 * i for i in range(n)], "offset_s": [0.1 * i for i in range(n)],
        "drift_ppm": [30.0 * i for i in range(n)], "until_s": 16.0,
    }


@pytest.mark.parametrize("stack", ["esb", "esi", "averaging", "entropy", "variance"])
def test_a_busy_swarm_is_identical(stack):
    """A denser, longer run per stack, with every kind of fault at once (a fixed trace)."""
    n = 8
    spec = busy_swarm(n)
    config = {"stack": stack}
    per_robot = run_trace(lambda robot: make_stack(config, robot, M), spec)
    assert per_robot == run_trace(vector_factory(config, n, M), spec)
    assert len(per_robot) > 800


# --------------------------------------------------------------------------- the neighbour table alone

# time steps on a grid too, so that now - heard_s == ttl_s (the expiry edge) happens exactly
steps = st.one_of(st.sampled_from([0.0, 0.25, 0.5, 1.0]), st.floats(0.0, 0.8))
table_ops = st.one_of(
    st.tuples(st.just("heard"), steps, st.integers(0, 5)),
    st.tuples(st.just("offer"), steps, st.integers(0, 5), st.integers(0, 6),
              st.lists(st.floats(0.0, 1.0), min_size=M, max_size=M)),
    st.tuples(st.just("live"), steps),
    st.tuples(st.just("states"), steps),
    st.tuples(st.just("disagreement"), steps, st.lists(st.floats(0.0, 1.0), min_size=M, max_size=M)),
    st.tuples(st.just("clear"), st.just(0.0)),
)


@given(st.lists(table_ops, max_size=60))
def test_bank_table_equals_neighbour_table(ops):
    ref = NeighbourTable(1.0)
    bank = StackBank(7, M)
    table = BankTable(bank, 6, 1.0)
    now = 0.0
    for op in ops:
        now += op[1]
        kind = op[0]
        if kind == "heard":
            ref.heard(now, op[2])
            table.heard(now, op[2])
        elif kind == "offer":
            assert ref.offer_state(now, op[2], op[3], op[4]) == table.offer_state(now, op[2], op[3], op[4])
        elif kind == "live":
            assert ref.live(now) == table.live(now)
        elif kind == "states":
            assert exact(ref.states(now)) == exact(table.states(now))
        elif kind == "disagreement":
            own = np.array(op[2])
            assert float.hex(ref.disagreement(now, own)) == float.hex(table.disagreement(now, own))
        else:
            ref.clear()
            table.clear()
    assert ref.live(now) == table.live(now)


def test_bank_table_edges_at_exactly_the_ttl():
    """A held state exactly ttl old is replaced by an older sequence number; an entry heard exactly
    ttl ago is gone (both tables, same answers)."""
    ref, table = NeighbourTable(1.0), BankTable(StackBank(3, M), 0, 1.0)
    for t in (ref, table):
        assert t.offer_state(0.0, 1, 5, [0.5, 0.25, 0.25])
        t.heard(0.5, 1)
        assert not t.offer_state(0.75, 1, 3, [0.25, 0.5, 0.25])
        assert t.offer_state(1.0, 1, 3, [0.25, 0.25, 0.5])
        assert t.live(1.5) == [1] and t.live(2.0) == []
    assert exact(ref.states(2.0)) == exact(table.states(2.0))


@pytest.mark.parametrize("m", range(2, 9))
def test_sum_of_squares_is_the_per_robot_dot(m):
    """NeighbourTable sums float(d @ d) per neighbour; the bank sums d_0 d_0 + d_1 d_1 + ... row-wise.
    They agree bit for bit only if this BLAS's dot adds in class order without fused multiply-adds."""
    rng = np.random.default_rng(m)
    A, B = rng.random((4000, m)), rng.random((4000, m)) * rng.random((4000, 1))
    D = A - B
    ours = sum_squares(D)
    assert all(float(d @ d) == x for d, x in zip(D, ours.tolist()))
    assert all(self_disagreement(a, b) == squared_distance(a, b) for a, b in zip(A, B))
    own, states = A[0], B[:9]
    per_robot = 0.0
    for state in states:
        d = own - state
        per_robot += float(d @ d)
    assert per_robot == total_disagreement(own, states)


# --------------------------------------------------------------------------- the periodic rules alone

@st.composite
def rule_steps(draw, max_heard: int = 8, max_steps: int = 12):
    """(M, steps): M classes (3, the unrolled case, or another), each step an own P and up to
    ``max_heard`` heard vectors."""
    m = draw(st.sampled_from([3, 3, 2, 5]))
    probabilities = st.lists(st.floats(0.0, 1.0), min_size=m, max_size=m)
    heard = st.lists(probabilities, max_size=max_heard)
    return m, draw(st.lists(st.tuples(probabilities, heard), min_size=1, max_size=max_steps))


@settings(max_examples=300)
@given(rule_steps(), st.sampled_from([0.6, 0.3]), st.integers(1, 3))
def test_bank_averaging_and_variance_rules_equal_theirs(case, on, hyst):
    """x_i, d, the counts and b of the bank's rules equal the per-robot rules' bit for bit, step by step."""
    m, steps = case
    avg, bank_avg = AveragingBelief(m, on, 0.4 * on, hyst), BankAveragingBelief(np.zeros(m), on, 0.4 * on, hyst)
    var, bank_var = NeighbourVarianceBelief(m, on, 0.2, 0.05, 0.3, hyst), BankVarianceBelief(m, on, 0.2, 0.05, 0.3, hyst)
    for own, heard in steps:
        P, rows = np.array(own), np.array(heard, dtype=float).reshape(len(heard), m)
        assert avg.update(P, list(rows)) == bank_avg.update(P, rows)
        assert exact(avg.x) == exact(bank_avg.x) and avg.counter.counts == bank_avg.counter.counts
        assert var.update(P, list(rows)) == bank_var.update(P, rows)
        assert exact(var.d) == exact(bank_var.d) and var.counter.counts == bank_var.counter.counts


@settings(max_examples=300)
@given(st.lists(st.tuples(st.lists(st.floats(0.0, 1.0), min_size=M, max_size=M), st.lists(st.tuples(st.integers(0, M - 1), st.floats(0.0, 1.0)), max_size=8)),
                min_size=1, max_size=12), st.sampled_from([0.5, 0.2]))
def test_bank_entropy_rule_equals_theirs(steps, on):
    ent, bank_ent = EntropyFusionBelief(M, on, 0.5 * on, 2), BankEntropyBelief(np.zeros(M), on, 0.5 * on, 2)
    for own, heard in steps:
        P = np.array(own)
        rows = np.array([(float(k), c) for k, c in heard]).reshape(len(heard), 2)
        assert ent.update(P, heard) == bank_ent.update(P, rows)
        assert exact(ent.support) == exact(bank_ent.support) and ent.counter.counts == bank_ent.counter.counts
        assert bank_ent.update(P, rows, own=ent.choice(P)) == ent.update(P, heard)
        assert exact(ent.support) == exact(bank_ent.support)


# --------------------------------------------------------------------------- who runs what


def test_the_simulator_uses_the_bank_for_builtin_stacks_only(monkeypatch):
    """Our built-in stacks run on the bank; a user ``module:Class`` per robot."""
    monkeypatch.delenv("SYNCSBC_STACKS", raising=False)
    for name in STACKS:
        factory = stack_factory({"stack": name}, 4, M)
        assert factory.bank is not None and isinstance(factory(0), type(make_stack({"stack": name}, 0, M)))
    assert isinstance(stack_factory({"stack": "esb"}, 4, M)(1), VectorESB)
    assert stack_factory({"stack": "entropy"}, 4, M).bank.state.shape == (4, 4, 2)
    config = {"stack": "syncsbc.protocols.examples.esb_entropy:EntropyESB"}  # the authors' rules: test_vector_authors.py
    assert stack_factory(config, 4, M).bank is None and vector_factory(config, 4, M) is None
    assert type(stack_factory({"stack": "esb"}, 4, M, "per-robot")(0)) is ESB
    assert bank_bytes(4000, M) > MAX_BANK_BYTES and stack_factory({"stack": "esb"}, 4000, M).bank is None
    monkeypatch.setenv("SYNCSBC_STACKS", "per-robot")
    assert type(stack_factory({"stack": "esb"}, 4, M)(0)) is ESB
    with pytest.raises(ValueError, match="stacks must be one of"):
        stack_factory({"stack": "esb"}, 4, M, "fast")


@pytest.mark.parametrize("stack", PERIODIC)
def test_a_run_directory_is_the_same_with_either(stack, monkeypatch, tmp_path):
    """The run-directory fixtures run no periodic stack; here a scenario running one writes the same files
    (beliefs, messages, metrics, summary) with the bank as with the per-robot classes."""
    assert_same_run_both_ways([f"protocol.stack={stack}"], monkeypatch, tmp_path)


def assert_same_run_both_ways(overrides: list[str], monkeypatch, tmp_path) -> None:
    """The ESB oracle example (30 s, with ``overrides``) run with the per-robot classes and with the bank
    writes the same files, and its robots talked (over 1000 deliveries)."""
    sys.path.insert(0, str(Path(__file__).parent / "fixtures"))
    import rundir_identity

    case = ("scenarios/examples/esb-oracle-aggregation.yaml", ["duration_s=30", *overrides])
    runs = {}
    for mode in ("per-robot", "auto"):
        monkeypatch.setenv("SYNCSBC_STACKS", mode)
        runs[mode] = rundir_identity.fingerprint_run(*case, tmp_path / mode)
    assert runs["per-robot"] == runs["auto"] and "messages.csv" in runs["auto"]
    assert json.loads((tmp_path / "auto" / "summary.json").read_text())["messages"]["delivered"] > 1000


def test_robots_own_their_rows_and_a_fresh_instance_resets_them():
    factory = vector_factory({"stack": "esb", "smoothing": {"init": "first"}}, 3, M)
    a, b = factory(0), factory(1)
    p = np.array([0.2, 0.7, 0.1])
    for robot in (a, b):
        robot.handle(0.0, Started())
    a.handle(0.1, PredictionReady(p))
    assert np.array_equal(factory.bank.P[0], p) and b.ewma.value is None
    factory(0)  # robot 0 built anew (a restart without state) empties its own rows only
    assert not factory.bank.P[0].any()
    b.handle(0.2, PredictionReady(p))
    assert np.array_equal(b.view().P, p)


# --------------------------------------------------------------------------- Stage 2's remembered values


def test_remembered_gossip_and_and_decoded_lanes_equal_computing_them():
    """The gossip AND, ESB's received-bits terms and IBS's decoded lanes come from memo tables: a hit
    must be what computing gives, for bools, ints and numpy bools alike, and an unhashable key works."""
    from syncsbc.protocols.stacks import _GOSSIP_TERMS, _gossip_terms
    from syncsbc.protocols.sync import gossip, ibs
    from syncsbc.protocols.sync.gossip import _and, memo
    vectors = [(True, False, True), (1, 1, 0), (np.True_, np.False_, np.True_), (0, 0, 0), (False, True, True)]
    for x in vectors:
        for y in vectors:
            assert _and(x, y) == tuple(bool(a) and bool(b) for a, b in zip(x, y))
            assert all(type(v) is bool for v in _and(x, y))
            bits, d, a = memo(_GOSSIP_TERMS, (x, y), _gossip_terms)
            assert bits == tuple(bool(v) for v in x) and all(type(v) is bool for v in bits)
            assert d == sum(bool(u) and not bool(v) for u, v in zip(x, y))
            assert a == sum(bool(u) and bool(v) for u, v in zip(x, y))
    assert _and([True, True], (True, False)) == (True, False)  # a list is not hashable: computed
    lane = ibs.Lane.from_wire((3, 1, (2, 0)))
    assert lane == ibs.Lane(3, 1, frozenset({0, 2})) and ibs.Lane.from_wire((3.0, 1, [0, 2])) == lane
    assert ibs.Lane.from_wire((3, 1, (0, 2))) is ibs.Lane.from_wire((3, 1, (0, 2)))
    table: dict = {}
    for k in range(5):
        assert memo(table, k, lambda v: v * 2, limit=3) == 2 * k and len(table) <= 3
    assert not hasattr(lane, "__dict__") and gossip.memo is memo
