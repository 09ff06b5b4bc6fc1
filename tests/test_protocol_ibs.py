"""IBS: the merge is commutative, associative, idempotent and never below an input; membership
changes only by the lane's owner; concurrent claims resolve to the greater (epoch, owner)."""

from hypothesis import given
from hypothesis import strategies as st

from syncsbc.protocols.sync.ibs import FREE, Ibs, IbsMessage, Lane, lane_leq, merge_lane, merge_lanes

M = 3
ROBOTS = 5
lanes = st.builds(
    Lane,
    epoch=st.integers(0, 4),
    owner=st.integers(FREE, ROBOTS - 1),
    members=st.frozensets(st.integers(0, ROBOTS - 1), max_size=ROBOTS),
)
views = st.tuples(*[lanes] * M)


@given(lanes, lanes, lanes)
def test_merge_is_a_join(a, b, c):
    assert merge_lane(a, b) == merge_lane(b, a)
    assert merge_lane(merge_lane(a, b), c) == merge_lane(a, merge_lane(b, c))
    assert merge_lane(a, a) == a
    m = merge_lane(a, b)
    assert m.key >= a.key and m.key >= b.key
    assert lane_leq(a, m) and lane_leq(b, m)


@given(views, views)
def test_lane_wise_merge(a, b):
    assert merge_lanes(a, b) == tuple(merge_lane(x, y) for x, y in zip(a, b))


# One robot (id 0) driven by merges of arbitrary neighbour views, steps and time.
ops = st.one_of(
    st.tuples(st.just("merge"), st.integers(1, ROBOTS - 1), views),
    st.tuples(st.just("step"), st.one_of(st.none(), st.integers(0, M - 1)), st.frozensets(st.integers(1, ROBOTS - 1))),
    st.tuples(st.just("wait"), st.floats(0.1, 3.0)),
)


@given(st.lists(ops, max_size=60))
def test_membership_changes_only_by_the_owner_and_only_its_own(schedule):
    ibs = Ibs(0, M, settle_s=0.5, lease_s=2.0)
    now = 0.0
    for op in schedule:
        before = list(ibs.lanes)
        if op[0] == "merge":
            ibs.merge(now, op[1], op[2])
            assert tuple(ibs.lanes) == merge_lanes(tuple(before), op[2])
        elif op[0] == "step":
            ibs.step(now, op[1], op[2])
            for a, b in zip(before, ibs.lanes):
                if a.members != b.members:
                    assert a.owner == 0  # only while holding the token
                    assert a.members ^ b.members <= {0}  # only its own membership
                    assert b.owner == FREE and b.epoch == a.epoch + 1  # committed and released
                assert b.key >= a.key
        else:
            now += op[1]


interleavings = st.lists(st.sampled_from(["i_hears_j", "j_hears_i", "step_i", "step_j", "wait"]), max_size=30)


@given(st.integers(0, M - 1), st.booleans(), interleavings)
def test_concurrent_claims_resolve_to_the_greater_owner(k, join, schedule):
    i, j = Ibs(1, M, lease_s=1e9), Ibs(2, M, lease_s=1e9)  # no takeover of a silent owner here
    desired = k if join else None
    if not join:  # both want to leave lane k: start with both listed
        i.lanes[k] = j.lanes[k] = Lane(0, FREE, frozenset({1, 2}))
    now = 0.0
    i.step(now, desired, {2})
    j.step(now, desired, {1})
    claim_i, claim_j = i.lanes[k].key, j.lanes[k].key
    assert claim_i == (1, 1) and claim_j == (1, 2)
    i_heard = j_heard = False
    committed_i = committed_j = False
    for op in schedule:
        if op == "i_hears_j":
            i.merge(now, 2, j.lanes)
            i_heard = i_heard or j.lanes[k].key >= claim_j
        elif op == "j_hears_i":
            j.merge(now, 1, i.lanes)
            j_heard = j_heard or i.lanes[k].key >= claim_i
        elif op == "step_i":
            i.step(now, desired, {2})
            committed_i = committed_i or (k, claim_i[0]) in i.commits
        elif op == "step_j":
            j.step(now, desired, {1})
            committed_j = committed_j or (k, claim_j[0]) in j.commits
        else:
            now += 0.6
        if i_heard:  # i yielded: its view holds j's claim or something later, never its own first claim
            assert i.lanes[k].key >= claim_j
            assert i.lanes[k].owner != 1 or i.lanes[k].epoch > claim_j[0]
        if j_heard:
            assert j.lanes[k].key >= claim_j
    assert not committed_i  # the lesser claim never commits: its neighbour never echoes it
    # once they talk, the greater commits its edit
    for _ in range(3):
        i.merge(now, 2, j.lanes)
        j.merge(now, 1, i.lanes)
        now += 0.6
        j.step(now, desired, {1})
        committed_j = committed_j or (k, claim_j[0]) in j.commits
    i.merge(now, 2, j.lanes)
    assert committed_j
    assert (2 in j.lanes[k].members) == join
    assert i.lanes[k].key >= j.lanes[k].key


def test_a_token_left_unchanged_for_the_lease_is_taken_over():
    i = Ibs(1, M, lease_s=2.0)
    i.merge(0.0, 2, (Lane(5, 2, frozenset()), Lane(), Lane()))  # robot 2 claimed lane 0, then went silent
    i.step(1.0, 0, set())
    assert i.lanes[0].key == (5, 2)  # still within the lease: wait
    i.step(2.5, 0, set())
    assert i.lanes[0].key == (6, 1)  # taken over
    i.step(3.0, 0, set())
    assert i.lanes[0] == Lane(7, FREE, frozenset({1}))


def test_message_size_counts_members():
    m = IbsMessage(sender=0, seq=1, state=(0.5, 0.25, 0.25), lanes=((3, FREE, (0, 1, 2)), (0, FREE, ()), (1, 4, ())))
    assert m.size_bytes() == 4 + 4 + 12 + 3 * (4 + 2 + 2) + 3 * 2
