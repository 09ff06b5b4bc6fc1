"""Mutants of the Stage-1 rules and of the parts every stack shares (trigger, EWMA, neighbours)."""

import numpy as np

from syncsbc.protocols import Averaging, EntropyFusion, PureSH, SampleHold
from syncsbc.protocols.belief.hysteresis import HysteresisCounter
from syncsbc.protocols.neighbours import NeighbourTable
from syncsbc.protocols.smoothing import Ewma
from syncsbc.protocols.trigger import EventTrigger


class _OffByOne(HysteresisCounter):
    def belief(self):
        return tuple(c >= self.hyst - 1 and c > 0 for c in self.counts)


class HysteresisOffByOne(SampleHold):
    """Believes a class one qualifying step early (count >= hyst - 1)."""

    CATCHES = ("specs",)

    def _init_components(self, now):
        super()._init_components(now)
        self.stage1.rule.counter.__class__ = _OffByOne


class EntropyHysteresisOffByOne(EntropyFusion):
    """Entropy fusion with the same off-by-one hysteresis."""

    CATCHES = ("specs",)

    def _init_components(self, now):
        super()._init_components(now)
        self.stage1.rule.counter.__class__ = _OffByOne


class QualifiesOnOffThreshold(SampleHold):
    """Sample-and-Hold qualifies a class on the off-threshold tau_off instead of tau."""

    CATCHES = ("specs",)

    def _init_components(self, now):
        super()._init_components(now)
        self.stage1.rule.tau = self.stage1.rule.tau_off


class TriggerInverted(SampleHold):
    """The event trigger fires when E_i < sigma n_i (the comparison turned round)."""

    CATCHES = ("specs",)
    ETC = True

    def _init_components(self, now):
        super()._init_components(now)

        class Inverted(EventTrigger):
            def decide(self, now, P, n, has_neighbours):
                if self.held is not None and has_neighbours and n > 0:
                    self.last_n = float(n)
                    d = np.asarray(P) - self.held
                    self.last_E = float(d @ d)
                    fire = self.last_E < self.sigma * n
                    if fire:
                        self.held = np.array(P, dtype=float, copy=True)
                        self.last_fire_s = float(now)
                    return fire
                return super().decide(now, P, n, has_neighbours)

        self.stage1.trigger.__class__ = Inverted


class _Immortal(NeighbourTable):
    def _purge(self, now):
        return None


class NeverForgetsNeighbours(SampleHold):
    """The neighbour table never expires anyone: robots long gone still count as live."""

    CATCHES = ("specs",)

    def _reset(self, now):
        super()._reset(now)
        self.table.__class__ = _Immortal


class _NoRamp(Ewma):
    def alpha(self):
        return self.alpha_start


class EwmaIgnoresRamp(Averaging):
    """Smooths with alpha_start for ever (the ramp never happens)."""

    CATCHES = ("specs", "agreement", "liveness")

    def _reset(self, now):
        super()._reset(now)
        self.ewma.__class__ = _NoRamp


class PureShLagsOneStep(PureSH):
    """PureSH reports s one step late (s is last step's b)."""

    CATCHES = ("invariants",)

    def on_belief(self, now, b):
        previous = self.b
        if b is None:
            return []
        return self._set_b(b) + self._set_s(previous)
