"""Our built-in stacks on a :class:`~.bank.StackBank`: the Sample-and-Hold ones (SampleHold, PureSH, ESB,
ESI) and the periodic Stage-1 ones (Averaging, EntropyFusion, NeighbourVariance).

Each class here is its per-robot stack (a subclass: same Stage 2, same actions, same messages) whose
EWMA and neighbour table are the bank's rows for its robot, and whose Stage 1 is the bank-backed twin
of its component (:class:`BankSampleHoldStage1` here, with the event trigger's I_i in the bank; the
periodic rules in ``periodic``), one pass over those rows per step. Equal to the per-robot stacks
event for event (tests/test_vector_stacks.py); the simulator uses them for these built-in stacks
(``syncsbc.pipeline.build``).

Build them with ``factory.vector_factory(config, n_robots, n_classes)``, or as
``VectorESB(robot_id, n_classes, bank=bank, **components)`` (a bank of ``bank_width(M)`` values per
neighbour: ``VectorEntropyFusion.bank_width(M)`` is 2).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from ..base import Protocol
from ..belief.sample_hold import SampleHoldBelief, SampleHoldStage1
from ..belief.stage import Stage1Step
from ..stacks import ESB, ESI, PureSH
from ..stage1 import Averaging, BeliefStack, EntropyFusion, NeighbourVariance, SampleHold
from .bank import BankEwma, BankTable, BankTrigger, StackBank, check_fits, total_disagreement
from .periodic import BankAveragingStage1, BankEntropyStage1, BankVarianceStage1


class FastSampleHoldBelief(SampleHoldBelief):
    """The Sample-and-Hold counter rule, its verdict on Python floats (``verdict``'s rule: w is the
    first index of the maximum, as ``np.argmax``; I is finite)."""

    def update(self, I: np.ndarray, n_i: float) -> tuple[bool, ...]:
        values = I.tolist()
        top = max(values)
        qualifies = top >= self.tau and n_i <= self.rho
        fails = (not qualifies) and (top < self.tau_off or n_i > self.rho_off)
        return self.counter.step(values.index(top), qualifies, fails)


class BankSampleHoldStage1(SampleHoldStage1):
    """``SampleHoldStage1`` on the bank: one scan of the robot's neighbour rows per step (n_i before
    the sample, and after it only when the trigger fired: otherwise I_i and the states are unchanged)."""

    @staticmethod
    def state_width(n_classes: int) -> int:
        """Values per neighbour its table holds: I_j, M of them."""
        return int(n_classes)

    def __init__(self, n_classes, params, table: BankTable, *, etc=False, bank: StackBank, robot: int):
        super(SampleHoldStage1, self).__init__(n_classes, params, table, etc=etc)
        t, r = params.trigger, params.belief
        self.trigger = BankTrigger(bank, robot, t.sigma, t.min_interval_s)
        self.rule = FastSampleHoldBelief(self.n_classes, r.tau, r.rho, r.hyst, r.tau_off, r.rho_off)
        self.n_i = 0.0

    def on_step(self, now: float, P: np.ndarray | None) -> Stage1Step:
        self.fired = False
        live, states = self.table.scan(now)
        self.live = live
        b = None
        trigger = self.trigger
        if P is not None:
            held = trigger.held
            n_before = 0.0 if held is None else total_disagreement(held, states)
            self.fired = trigger.decide(now, P, n_before, has_neighbours=len(states) > 0)
            self.n_i = total_disagreement(trigger.held, states) if self.fired else n_before
            b = self.rule.update(trigger.held, self.n_i)
        return Stage1Step(trigger.held is not None and (self.fired or not self.etc), b)


class Banked(BeliefStack):
    """Mixin for one of our ``BeliefStack`` classes: its EWMA, table and Stage 1 (``BANK_STAGE1``, the
    bank-backed twin of its ``STAGE1``) live in ``bank`` (keyword ``bank``; the robot's rows are reset
    at construction and at every Started)."""

    BANK_STAGE1: ClassVar[type] = BankSampleHoldStage1

    def __init__(self, robot_id: int, n_classes: int, *, bank: StackBank, **components: Any):
        check_fits(bank, robot_id, n_classes, self.bank_width(int(n_classes)))
        self.bank = bank
        super().__init__(robot_id, n_classes, **components)

    @classmethod
    def bank_width(cls, n_classes: int) -> int:
        """Values per neighbour the bank of this stack holds (``StackBank``'s ``width``)."""
        return cls.BANK_STAGE1.state_width(int(n_classes))

    def _init_components(self, now: float) -> None:
        p, r = self.params, self.robot_id
        self.ewma = BankEwma(self.bank, r, p.smoothing)
        self.table = BankTable(self.bank, r, p.consensus.neighbour_ttl_s)
        super()._init_components(now)

    def make_stage1(self):
        return self.BANK_STAGE1(self.n_classes, self.params, self.table, etc=self.ETC,
                                bank=self.bank, robot=self.robot_id)


class VectorSampleHold(Banked, SampleHold):
    """``SampleHold`` on a bank."""


class VectorPureSH(Banked, PureSH):
    """``PureSH`` on a bank."""


class VectorESB(Banked, ESB):
    """``ESB`` on a bank."""


class VectorESI(Banked, ESI):
    """``ESI`` on a bank."""


class VectorAveraging(Banked, Averaging):
    """``Averaging`` on a bank."""

    BANK_STAGE1 = BankAveragingStage1


class VectorEntropyFusion(Banked, EntropyFusion):
    """``EntropyFusion`` on a bank (of state width 2)."""

    BANK_STAGE1 = BankEntropyStage1


class VectorNeighbourVariance(Banked, NeighbourVariance):
    """``NeighbourVariance`` on a bank."""

    BANK_STAGE1 = BankVarianceStage1


#: per-robot built-in stack -> its bank-backed twin
VECTOR_STACKS: dict[type[Protocol], type[Banked]] = {
    SampleHold: VectorSampleHold,
    PureSH: VectorPureSH,
    ESB: VectorESB,
    ESI: VectorESI,
    Averaging: VectorAveraging,
    EntropyFusion: VectorEntropyFusion,
    NeighbourVariance: VectorNeighbourVariance,
}

