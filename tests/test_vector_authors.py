"""The authors' stacks on the bank (syncsbc.protocols.vector.authors) equal the per-robot ones.

The same harness comparison as tests/test_vector_stacks.py (random traces: changing graphs, loss,
reordering delays, duplicates, late boots, clock offsets and drift, crashes, restarts with and without
state) for every stack under ``rules: authors`` (ESB, ESI, Sample-and-Hold, PureSH, averaging, entropy,
variance) with random parameters of the authors' components: every event each robot handled gives the
same actions at the same local times and the same view, float for float. Plus the numpy reductions
the twins reproduce on their own arrays, the table's zero rows, the simulator's choice and a run
directory with ``rules: authors`` both ways.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from syncsbc.pipeline.build import MAX_BANK_BYTES, stack_factory
from syncsbc.protocols import MessageReceived, PredictionReady, Started, make_stack
from syncsbc.protocols.authors import AUTHORS_STACKS
from syncsbc.protocols.authors.stage1 import authors_certainty, entropy_fusion, mean_square_difference, one_hop_mean
from syncsbc.protocols.trigger import StateMessage
from syncsbc.protocols.vector import AUTHORS_VECTOR_STACKS, StackBank, bank_bytes, vector_factory
from syncsbc.protocols.vector.authors import (ForgettingRowsTable, LiveRowsTable, VectorAuthorsAveraging,
                                             VectorAuthorsEntropy, VectorAuthorsVariance, certainty, squared_distances)
from test_vector_stacks import (M, assert_same_run_both_ways, busy_swarm, draw_swarm, exact, rule_steps, run_trace,
                                trace_spec)

STACKS = ("esb", "esi", "sample_hold", "pure_sh", "averaging", "entropy", "variance")
SAMPLE_HOLD = ("esb", "esi", "sample_hold", "pure_sh")


@st.composite
def specs(draw):
    n, spans, crashes = draw_swarm(draw)
    stack = draw(st.sampled_from(STACKS))
    components: dict = {
        "consensus": {"step_s": draw(st.sampled_from([0.5, 0.3])),
                      "neighbour_ttl_s": draw(st.sampled_from([3.0, 1.0, 0.7]))},
        "smoothing": {"ramp_steps": draw(st.sampled_from([150, 5, 1])),
                      "alpha_start": draw(st.sampled_from([0.05, 0.3]))},
    }
    if stack in SAMPLE_HOLD:
        components["trigger"] = {"sigma": draw(st.sampled_from([0.02211, 0.0, 0.5]))}
        components["belief"] = {"hyst": draw(st.integers(1, 5)), "tau": draw(st.sampled_from([0.616, 0.45]))}
    elif stack == "averaging":
        components["belief"] = {"ep": draw(st.sampled_from([0.1, 0.4])), "off": draw(st.sampled_from([0.4, 0.2])),
                                "hyst": draw(st.integers(0, 3))}
    elif stack == "entropy":
        components["belief"] = {"bonus": draw(st.sampled_from([0.2, 0.0])), "gate": draw(st.sampled_from([0.5, 0.3]))}
    else:
        components["belief"] = {"eps": draw(st.sampled_from([0.012, 0.1])), "hyst": draw(st.integers(0, 5))}
    if stack in ("sample_hold", "pure_sh"):
        components["dropout"] = {"seed": draw(st.integers(0, 100))}
    if stack == "esb":
        components["gossip"] = {"quiet_s": draw(st.sampled_from([3.0, 0.5])),
                                "roll_s": draw(st.sampled_from([0.8, 1.3]))}
    if stack == "esi":
        components["ibs"] = {"version": draw(st.sampled_from(["c95134a", "5c8d1c2"])),
                             "token_ids": draw(st.sampled_from([0, 0, 2])),
                             "quiet_s": draw(st.sampled_from([2.0, 0.5]))}
    return trace_spec(draw, stack, components, n, spans, crashes)


def compare(config: dict, spec: dict) -> int:
    per_robot = run_trace(lambda robot: make_stack(config, robot, M), spec)
    vector = run_trace(vector_factory(config, spec["n"], M), spec)
    assert len(vector) == len(per_robot)
    for i, (a, b) in enumerate(zip(per_robot, vector)):
        assert a == b, f"event {i} of {len(per_robot)} differs"
    return len(per_robot)


@settings(max_examples=40, deadline=None)
@given(specs())
def test_random_traces_are_identical(spec):
    compare({"stack": spec["stack"], "rules": "authors", **spec["components"]}, spec)


@pytest.mark.parametrize("stack", STACKS)
def test_a_busy_swarm_is_identical(stack):
    """A denser, longer run per stack (8 robots: up to 7 neighbours, 8 rows in a mean), every kind of
    fault at once, the sawtooth EWMA restarting (ramp of 5 predictions) (a fixed trace)."""
    spec = busy_swarm(8)
    assert compare({"stack": stack, "rules": "authors", "smoothing": {"ramp_steps": 5}}, spec) > 800


# --------------------------------------------------------------------------- the reductions alone


@settings(max_examples=200)
@given(rule_steps(max_heard=20, max_steps=6), st.sampled_from([0.2, 0.0]))  # past numpy's pairwise blocks of 8
def test_the_twins_arithmetic_equals_the_rules_functions(case, bonus):
    """The one-hop mean, the mean squared difference, the fused P, each certainty and each ||I - I_j||^2
    the twins compute from a (K, M) copy equal the per-robot functions on lists of arrays, bit for bit."""
    m, steps = case
    bank = StackBank(3, m)  # one robot each: x and the fused P live in their robots' rows of bank.held
    avg = VectorAuthorsAveraging(0, m, bank=bank)
    ent, var = VectorAuthorsEntropy(1, m, bank=bank, belief={"bonus": bonus}), VectorAuthorsVariance(2, m, bank=bank)
    for own, heard in steps:
        P, rows = np.array(own), np.array(heard, dtype=float).reshape(len(heard), m)
        listed = [np.array(h) for h in heard]
        for stack in (avg, ent, var):
            stack._rows = rows
            stack._rule(0.0, P)
        assert exact(avg.x) == exact(one_hop_mean(P, listed))
        assert exact(ent.fused) == exact(entropy_fusion(P, listed, bonus))
        assert exact(var.d) == exact(mean_square_difference(P, listed))
        assert [certainty(h, math.log(m)) for h in heard] == [authors_certainty(x) for x in listed]
        assert squared_distances(P, rows) == [float((P - x) @ (P - x)) for x in listed]


def test_the_table_reads_zeros_for_a_robot_heard_again_or_without_a_value():
    bank = StackBank(4, M)
    stage1, esb = ForgettingRowsTable(bank, 0, 1.0), LiveRowsTable(StackBank(4, M), 0, 1.0)
    assert stage1.offer_state(0.0, 2, 1, [0.5, 0.25, 0.25])
    stage1.heard(0.5, 3)
    live, rows = stage1.scan_live(0.5)
    assert live == (2, 3) and rows.tolist() == [[0.5, 0.25, 0.25], [0.0, 0.0, 0.0]]
    assert stage1.scan_live(1.2)[0] == (3,)  # robot 2 expired ...
    stage1.heard(1.3, 2)  # ... and heard again: no value until its next one
    assert stage1.scan_live(1.3)[1].tolist() == [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    esb._state[2] = [0.5, 0.25, 0.25]  # ESB's last_state outlives the entry
    esb.heard(0.0, 2)
    assert esb.scan_live(1.2)[0] == ()
    esb.heard(1.3, 2)
    assert esb.scan_live(1.3)[1].tolist() == [[0.5, 0.25, 0.25]]


# --------------------------------------------------------------------------- who runs what


def test_the_simulator_uses_the_bank_for_the_authors_stacks(monkeypatch):
    monkeypatch.delenv("SYNCSBC_STACKS", raising=False)
    assert set(AUTHORS_STACKS) == set(STACKS)
    for name in STACKS:
        config = {"stack": name, "rules": "authors"}
        factory = stack_factory(config, 4, M)
        per_robot = type(make_stack(config, 0, M))
        assert factory.bank is not None and type(factory(0)) is AUTHORS_VECTOR_STACKS[per_robot]
        assert isinstance(factory(1), per_robot) and factory(1).name == per_robot.name
        assert type(stack_factory(config, 4, M, "per-robot")(0)) is per_robot
        assert bank_bytes(4000, M) > MAX_BANK_BYTES and type(stack_factory(config, 4000, M)(0)) is per_robot


def test_a_restart_empties_the_robots_rows_only():
    factory = vector_factory({"stack": "esb", "rules": "authors"}, 3, M)
    a, b = factory(0), factory(1)
    for robot in (a, b):
        robot.handle(0.0, Started())
    a.handle(0.1, PredictionReady(np.array([0.2, 0.7, 0.1])))
    b.handle(0.1, PredictionReady(np.array([0.2, 0.7, 0.1])))
    a.handle(0.2, MessageReceived(StateMessage(sender=2, seq=1, state=(0.25, 0.5, 0.25))))
    assert factory.bank.state[0, 2].tolist() == [0.25, 0.5, 0.25] and factory.bank.P[0].any()
    a.handle(0.3, Started())
    assert not factory.bank.state[0].any() and not factory.bank.P[0].any() and factory.bank.P[1].any()


@pytest.mark.parametrize("stack", STACKS)
def test_a_run_directory_is_the_same_with_either(stack, monkeypatch, tmp_path):
    """A scenario under ``rules: authors`` writes the same files (beliefs, messages, metrics, summary)
    with the bank as with the per-robot classes."""
    assert_same_run_both_ways(["protocol.rules=authors", f"protocol.stack={stack}"], monkeypatch, tmp_path)
