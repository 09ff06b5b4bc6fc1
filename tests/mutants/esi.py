"""Mutants of ESI (event trigger + Sample-and-Hold + Integrated Belief Synchronizer)."""

import time

from syncsbc.protocols import ESI
from syncsbc.protocols.sync.ibs import FREE, Ibs, Lane


def _ibs_like(proto, cls):
    i = proto.params.ibs
    return cls(proto.robot_id, proto.n_classes, i.settle_s, i.lease_s, 0.0)


class _StaleEpochIbs(Ibs):
    def merge(self, now, sender, lanes):
        lanes = list(lanes)
        for k, theirs in enumerate(lanes):
            mine = self.lanes[k]
            if theirs.epoch < mine.epoch and theirs.members - mine.members:
                self.lanes[k] = theirs  # accepts the stale lane because it lists more robots
        return super().merge(now, sender, lanes)


class AcceptsStaleEpoch(ESI):
    """IBS takes a lane from an older epoch when it lists more robots."""

    CATCHES = ("invariants",)

    def _init_components(self, now):
        super()._init_components(now)
        self.ibs = _ibs_like(self, _StaleEpochIbs)


class _TieIbs(Ibs):
    def merge(self, now, sender, lanes):
        lanes = list(lanes)
        for k, theirs in enumerate(lanes):
            mine = self.lanes[k]
            if theirs.epoch == mine.epoch and mine.owner != FREE and theirs.owner != mine.owner:
                lanes[k] = mine  # a tie on the epoch: keep our own token, ignore the other owner
        return super().merge(now, sender, lanes)


class IgnoresTokenTie(ESI):
    """Two claims of the same epoch: keeps its own instead of yielding to the greater owner id."""

    CATCHES = ("invariants",)

    def _init_components(self, now):
        super()._init_components(now)
        self.ibs = _ibs_like(self, _TieIbs)


class NeverResendsClaim(ESI):
    """Sends each new lane view once: later messages carry no lanes until the view changes again, so
    a claim, echo or commit lost on the way is never sent again."""

    CATCHES = ("liveness",)

    def _init_components(self, now):
        super()._init_components(now)
        self._last_lanes = None

    def _message(self):
        message = super()._message()
        if message.lanes == self._last_lanes:
            return type(message)(sender=message.sender, seq=message.seq, state=message.state, lanes=())
        self._last_lanes = message.lanes
        return message


class _ForgetfulIbs(Ibs):
    """Ibs.step with one change: the robot's own membership comes from the commits it made since its
    last start (``joined``), not from the lanes it holds."""

    def __init__(self, *args):
        super().__init__(*args)
        self.joined: set[int] = set()

    def step(self, now, desired, live):
        live = set(live)
        self.commits = []
        changed = False
        for k in range(self.n_classes):
            lane = self.lanes[k]
            want = k == desired
            has = k in self.joined  # the bug: forgets the lanes that list it after a restart
            if lane.owner == self.me:
                since = self.claims.setdefault(k, now)
                acks = self.acks.setdefault(k, set())
                if now - since >= self.settle_s and live <= acks:
                    members = lane.members | {self.me} if want else lane.members - {self.me}
                    (self.joined.add if want else self.joined.discard)(k)
                    self.lanes[k] = Lane(lane.epoch + 1, FREE, frozenset(members))
                    self.commits.append((k, lane.epoch))
                    del self.claims[k], self.acks[k]
                    self.key_since[k] = now
                    changed = True
                else:
                    self.dirty = True
                continue
            self.claims.pop(k, None)
            self.acks.pop(k, None)
            held = lane.owner != FREE
            expired = held and now - self.key_since[k] >= self.lease_s
            if (want != has and not held) or expired:
                self.lanes[k] = Lane(lane.epoch + 1, self.me, lane.members)
                self.claims[k] = now
                self.acks[k] = set()
                self.key_since[k] = now
                changed = True
        if changed:
            self.changed_s = now
            self.dirty = True
        return changed


class ForgetsMembershipOnRestart(ESI):
    """After a restart, does not notice it is still listed in a lane it no longer believes."""

    CATCHES = ("specs", "liveness")

    def _init_components(self, now):
        super()._init_components(now)
        self.ibs = _ibs_like(self, _ForgetfulIbs)


class InvertedAnomaly(ESI):
    """Counts agreeing with the largest lane as an anomaly, and disagreeing as agreement."""

    CATCHES = ("specs",)

    def _init_components(self, now):
        super()._init_components(now)
        counter = self.anomaly
        observe = counter.observe
        counter.observe = lambda disagreements=0, agreements=0: observe(agreements, disagreements)


class ConcludesWithTokenHeld(ESI):
    """Concludes while one of its own claims is still open."""

    CATCHES = ("invariants",)

    def _on_quiet(self, now):
        actions = super()._on_quiet(now)
        r = self.ibs.result(self.live_at_check)
        if r is not None and self.live_at_check and not any(self.s):
            actions += self._set_s(tuple(k == r for k in range(self.n_classes)))
        return actions


class ReadsWallClock(ESI):
    """Reads the wall clock (here into its view, where a log would record it) besides the local time it is given."""

    CATCHES = ("deterministic", "isolated")

    def _extra(self):
        extra = super()._extra()
        extra["wall_s"] = time.perf_counter()
        return extra


class MutatesReceivedMessage(ESI):
    """Rewrites the lanes of a message it received (frozen dataclasses can still be written)."""

    CATCHES = ("isolated", "invariants")

    def _receive(self, now, message):
        actions = super()._receive(now, message)
        if getattr(message, "lanes", None):
            object.__setattr__(message, "lanes", tuple((e, o, ()) for e, o, _ in message.lanes))
        return actions
