"""The periodic Stage-1 rules (averaging, entropy fusion, neighbour variance) on a :class:`~.bank.StackBank`.

Each component here is its per-robot component (a subclass: same messages, same view) whose neighbour
table is a :class:`~.bank.BankTable` and whose shown vector (x_i, the support, the shared P_i) is its
robot's row of ``bank.held``. A step is one scan of the robot's neighbour rows (one purge, one copy of
the live neighbours' shared values, by id) and the rule on Python floats, with the same IEEE
operations in the same order as the per-robot rule: sums over the robot and then its neighbours in
ascending id order, each square as x * x (what numpy's ``x ** 2`` computes), w the first index of the
maximum (``np.argmax``). The entropy certainty c_i stays the per-robot ``certainty`` (numpy's log and
sum), so it is the same by construction. The hysteresis counter is the per-robot one.
"""

from __future__ import annotations

import numpy as np

from ..belief.averaging import AveragingBelief, AveragingStage1
from ..belief.entropy import EntropyFusionBelief, EntropyStage1
from ..belief.stage import Stage1Step
from ..belief.variance import NeighbourVarianceBelief, VarianceStage1, select
from .bank import BankTable, StackBank


def _sum_rows(first: list[float], rows: list[list[float]]) -> list[float]:
    """first + rows[0] + rows[1] + ..., per class, added in that order (unrolled for M = 3)."""
    if len(first) == 3:
        t0, t1, t2 = first
        for a, b, c in rows:
            t0 += a
            t1 += b
            t2 += c
        return [t0, t1, t2]
    total = list(first)
    for row in rows:
        total = [a + b for a, b in zip(total, row)]
    return total


def _squared_differences(p: list[float], rows: list[list[float]]) -> list[float]:
    """Per class k, 0.0 + (p_k - rows[0]_k)^2 + (p_k - rows[1]_k)^2 + ..., each square as e * e, in row
    order (unrolled for M = 3)."""
    if len(p) == 3:
        p0, p1, p2 = p
        d0 = d1 = d2 = 0.0
        for a, b, c in rows:
            e0, e1, e2 = p0 - a, p1 - b, p2 - c
            d0 += e0 * e0
            d1 += e1 * e1
            d2 += e2 * e2
        return [d0, d1, d2]
    d = [0.0] * len(p)
    for row in rows:
        for k, (a, b) in enumerate(zip(p, row)):
            e = a - b
            d[k] += e * e
    return d


class BankAveragingBelief(AveragingBelief):
    """``AveragingBelief`` with x_i in ``row`` (its robot's row of ``bank.held``); ``update`` takes the
    live neighbours' x_j as a (K, M) array, by id."""

    def __init__(self, row: np.ndarray, on: float = 0.6, off: float = 0.4, hyst: int = 5):
        super().__init__(len(row), on, off, hyst)
        self.x = row

    def update(self, P: np.ndarray, heard: np.ndarray) -> tuple[bool, ...]:
        count = 1 + len(heard)
        x = [v / count for v in _sum_rows(P.tolist(), heard.tolist())]
        self.x[:] = x
        top = max(x)
        qualifies = top >= self.on
        return self.counter.step(x.index(top), qualifies, (not qualifies) and top < self.off)


class BankEntropyBelief(EntropyFusionBelief):
    """``EntropyFusionBelief`` with the support in ``row``; ``update`` takes the live neighbours'
    (k_j, c_j) as a (K, 2) array, by id, and the robot's own (k_i, c_i) when already computed."""

    def __init__(self, row: np.ndarray, on: float = 0.5, off: float = 0.3, hyst: int = 5):
        super().__init__(len(row), on, off, hyst)
        self.support = row

    def update(self, P: np.ndarray, heard: np.ndarray, own: tuple[int, float] | None = None) -> tuple[bool, ...]:
        choice, c = self.choice(P) if own is None else own
        votes = [0.0] * self.n_classes
        votes[choice] += c
        count = 1
        for k, cj in heard.tolist():
            votes[int(k)] += cj
            count += 1
        support = [v / count for v in votes]
        self.support[:] = support
        top = max(support)
        qualifies = top >= self.on
        return self.counter.step(support.index(top), qualifies, (not qualifies) and top < self.off)


class BankVarianceBelief(NeighbourVarianceBelief):
    """``NeighbourVarianceBelief`` whose ``update`` takes the live neighbours' P_j as a (K, M) array, by id."""

    def update(self, P: np.ndarray, heard: np.ndarray) -> tuple[bool, ...]:
        p = P.tolist()
        d = _squared_differences(p, heard.tolist())
        self.d = np.array(d)
        w, candidate = select(P, d, self.on)
        qualifies = candidate and d[w] <= self.max_d
        fails = (not qualifies) and (p[w] < self.off or d[w] > self.off_d)
        return self.counter.step(w, qualifies, fails)


class BankPeriodic:
    """Mixin for a ``PeriodicStage1`` subclass: its shown vector is the robot's row of ``bank.held``
    (reset at construction), and a step reads the neighbours' values in one ``BankTable.scan``.
    Subclasses set ``rule`` from ``self._row`` in ``_bank_rule``."""

    @staticmethod
    def state_width(n_classes: int) -> int:
        """Values per neighbour its table holds (the width of ``bank.state``): the M of the shared vector."""
        return int(n_classes)

    def __init__(self, n_classes, params, table: BankTable, *, etc=False, bank: StackBank, robot: int):
        super().__init__(n_classes, params, table, etc=etc)
        self._row = bank.held[robot]
        self._row[:] = 0.0
        self.rule = self._bank_rule(params.belief)

    def _bank_rule(self, r):
        """The bank-backed belief rule for belief parameters ``r``, on ``self._row`` (each subclass's own)."""
        raise NotImplementedError(f"{type(self).__name__} must define _bank_rule")

    def _fuse(self, P: np.ndarray, heard: np.ndarray) -> tuple[bool, ...]:
        return self.rule.update(P, heard)

    def on_step(self, now: float, P: np.ndarray | None) -> Stage1Step:
        if P is not None:
            self._remember(P)
        live, heard = self.table.scan(now)
        self.live = live
        self.fired = P is not None
        if P is None:
            return Stage1Step(False, None)
        return Stage1Step(True, self._fuse(P, heard))


class BankAveragingStage1(BankPeriodic, AveragingStage1):
    """``AveragingStage1`` on the bank: x_i is the robot's row of ``bank.held``."""

    def _bank_rule(self, r) -> BankAveragingBelief:
        return BankAveragingBelief(self._row, r.on, r.off, r.hyst)


class BankEntropyStage1(BankPeriodic, EntropyStage1):
    """``EntropyStage1`` on the bank: the support is the robot's row of ``bank.held``; the table holds
    (k_j, c_j) per neighbour (a bank of state width 2)."""

    @staticmethod
    def state_width(n_classes: int) -> int:
        """(k_j, c_j): two values per neighbour."""
        return 2

    def _bank_rule(self, r) -> BankEntropyBelief:
        return BankEntropyBelief(self._row, r.on, r.off, r.hyst)

    def _fuse(self, P: np.ndarray, heard: np.ndarray) -> tuple[bool, ...]:
        return self.rule.update(P, heard, own=self._choice)


class BankVarianceStage1(BankPeriodic, VarianceStage1):
    """``VarianceStage1`` on the bank: the shared P_i is copied into the robot's row of ``bank.held``."""

    def __init__(self, n_classes, params, table: BankTable, *, etc=False, bank: StackBank, robot: int):
        super().__init__(n_classes, params, table, etc=etc, bank=bank, robot=robot)
        self._shared = self._row

    def _bank_rule(self, r) -> BankVarianceBelief:
        return BankVarianceBelief(self.n_classes, r.on, r.off, r.max_d, r.off_d, r.hyst)

    def _remember(self, P: np.ndarray) -> None:
        self._row[:] = P
        self._shared = self._row
