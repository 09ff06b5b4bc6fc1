"""Boolean gossip: epochs never decrease, within an epoch a bit only goes 1 -> 0, and without rolls
on a connected static graph the bits reach the AND of the initial bits within the diameter in rounds."""

from functools import reduce

from hypothesis import given
from hypothesis import strategies as st

from syncsbc.protocols.sync.gossip import BooleanGossip, GossipMessage
from syncsbc.testing.strategies import connected_graphs

M = 3
bits = st.tuples(*[st.booleans()] * M)
ops = st.one_of(
    st.tuples(st.just("roll"), bits),
    st.tuples(st.just("receive"), st.integers(0, 8), bits, bits),
    st.tuples(st.just("restrict"), bits),
)


@given(st.lists(ops, max_size=60))
def test_epochs_never_decrease_and_bits_only_fall_within_an_epoch(schedule):
    g = BooleanGossip(M)
    for t, op in enumerate(schedule):
        epoch, before = g.epoch, g.bits
        if op[0] == "roll":
            g.roll(t, op[1])
            assert g.epoch == epoch + 1 and g.bits == op[1]
        elif op[0] == "receive":
            adopted, _ = g.receive(t, op[1], op[2], op[3])
            assert adopted == (op[1] > epoch)
            if op[1] < epoch:
                assert (g.epoch, g.bits) == (epoch, before)  # older epochs are ignored
        else:
            g.restrict(t, op[1])
        assert g.epoch >= epoch
        if g.epoch == epoch:
            assert all(b <= a for a, b in zip(before, g.bits))


@given(connected_graphs(2, 8), st.data())
def test_bits_reach_the_and_within_the_diameter(graph, data):
    initial = [data.draw(bits) for _ in range(graph.n)]
    want = reduce(lambda a, b: tuple(x and y for x, y in zip(a, b)), initial)
    robots = [BooleanGossip(M) for _ in range(graph.n)]
    for g, b in zip(robots, initial):
        g.roll(0.0, b)  # everyone in epoch 1 with its own bits; no further rolls
    outbox = [g.message(i) for i, g in enumerate(robots)]  # round 0: everyone speaks once
    for round_ in range(1, graph.diameter() + 1):
        for message in outbox:
            for j in graph.neighbours(message.sender):
                robots[j].receive(float(round_), message.epoch, message.bits, initial[j])
        outbox = []
        for i, g in enumerate(robots):
            if g.dirty:
                g.dirty = False
                outbox.append(g.message(i))
    assert all(g.bits == want for g in robots)
    assert all(g.epoch == 1 for g in robots)


def test_message_size():
    assert GossipMessage(sender=0, epoch=7, bits=(True, False, True)).size_bytes() == 4 + 4 + 1
    assert GossipMessage(sender=0, epoch=7, bits=(False,) * 9).size_bytes() == 4 + 4 + 2
