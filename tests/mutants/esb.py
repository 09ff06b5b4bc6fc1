"""Mutants of ESB (event trigger + Sample-and-Hold + Boolean gossip)."""

from syncsbc.protocols import ESB
from syncsbc.protocols.stacks import GOSSIP_MERGE
from syncsbc.protocols.sync.gossip import BooleanGossip


class _OrGossip(BooleanGossip):
    def receive(self, now, epoch, bits, b):
        if epoch < self.epoch:
            return False, False
        adopted = epoch > self.epoch
        self.epoch = max(self.epoch, int(epoch))
        new = tuple(x or y for x, y in zip(self.bits, bits))  # OR instead of AND
        changed = self._set(now, new)
        if adopted or changed:
            self.dirty = True
        return adopted, changed


class GossipOrsInsteadOfAnds(ESB):
    """Boolean gossip folds neighbours' bits in with OR instead of AND."""

    CATCHES = ("invariants", "specs")

    def _init_components(self, now):
        super()._init_components(now)
        self.gossip = _OrGossip(self.n_classes, now)


class NeverRebroadcasts(ESB):
    """A change of the gossip state learnt from a neighbour is never re-broadcast (only epoch rolls send)."""

    CATCHES = ("specs",)

    def _schedule_merge(self):
        return []


class MergeTimerSendsNothing(ESB):
    """The merge timer clears the pending change without broadcasting it."""

    CATCHES = ("specs",)

    def _on_merge(self, now):
        self._merge_pending = False
        self.gossip.dirty = False
        return []


class ConcludesBeforeQuiet(ESB):
    """Concludes at half the quiet period."""

    CATCHES = ("invariants",)

    def _on_quiet(self, now):
        g = self.params.gossip
        actions = super()._on_quiet(now)
        z = self.gossip.bits
        if any(z) and now - self.gossip.changed_s >= g.quiet_s / 2 and len(self.live_at_check) >= g.min_neighbours:
            actions += self._set_s(z)
        return actions


class InvertedAnomalyCounter(ESB):
    """Agreements raise the anomaly count and disagreements lower it."""

    CATCHES = ("specs",)

    def _init_components(self, now):
        super()._init_components(now)
        counter = self.anomaly
        observe = counter.observe
        counter.observe = lambda disagreements=0, agreements=0: observe(agreements, disagreements)


class CountsEveryDuplicate(ESB):
    """Counts a neighbour's gossip towards the anomaly on every copy heard, not once per epoch."""

    CATCHES = ("specs",)

    def _receive(self, now, message):
        self._counted.clear()
        return super()._receive(now, message)


class AdoptsWithoutOwnBelief(ESB):
    """On adopting a higher epoch takes the neighbour's bits as they are (no AND with its own belief)."""

    CATCHES = ("specs", "invariants")

    def _init_components(self, now):
        super()._init_components(now)

        class Adopting(BooleanGossip):
            def receive(self, now, epoch, bits, b):
                if epoch > self.epoch:
                    self.epoch = int(epoch)
                    self._set(now, tuple(bool(x) for x in bits))
                    self.dirty = True
                    return True, True
                return super().receive(now, epoch, bits, b)

        self.gossip = Adopting(self.n_classes, now)


class CountsOwnEcho(ESB):
    """Does not recognise its own broadcasts: an echo makes it its own live neighbour."""

    CATCHES = ("specs",)

    def on_message(self, now, message):
        self.table.heard(now, message.sender)
        return self._receive(now, message)


class SharedCountedTable(ESB):
    """Keeps the once-per-epoch anomaly bookkeeping in one class-level dict shared by all robots."""

    CATCHES = ("isolated", "deterministic", "specs")
    counted_by_all: dict = {}

    def _init_components(self, now):
        super()._init_components(now)
        self._counted = self.counted_by_all


class MergeTimerTooLate(ESB):
    """Schedules the merge announcement under the wrong timer name, so it never fires."""

    CATCHES = ("specs",)

    def _schedule_merge(self):
        actions = super()._schedule_merge()
        return [type(a)(GOSSIP_MERGE + ".late", a.delay_s) if getattr(a, "name", None) == GOSSIP_MERGE else a for a in actions]
