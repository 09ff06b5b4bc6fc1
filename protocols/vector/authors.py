"""The authors' rule set (``protocols/authors``) on a :class:`~.bank.StackBank`: their ESB, ESI,
Sample-and-Hold, PureSH, averaging, entropy fusion and neighbour variance.

Each class here is the authors' per-robot stack (a subclass: same timers, same messages, same view)
whose Stage-1 state lives in its robot's rows of the bank: the authors' EWMA P (sawtooth alpha) in
``bank.P``, the held I (or the averaging's x, the entropy rule's fused P) in ``bank.held``, and the last
value heard from each robot in ``bank.state``. A step reads its live neighbours' values in one copy
(:class:`LiveRowsTable`) and computes the disagreement, E, the trigger and the counter rule on Python
floats, with the same IEEE operations in the same order as the per-robot rule (sums from 0.0 in
ascending id order, each ||x||^2 as x_0 x_0 + x_1 x_1 + ..., PureSH's ``sum()`` kept as ``sum()``).
Where the per-robot rule reduces with numpy (the averaging's and the variance's ``np.mean`` over
robots, the entropy rule's ``total.sum()``), the twin calls the same numpy reduction on an array of
the same values, shape and layout. What is drawn at random (PureSH's neighbour dropout) is the
per-robot ``Dropout`` itself, drawing the same numbers in the same order. Stage 2 (the authors'
gossip, IBS lanes, tokens and quiet checks) and the hysteresis counter are the per-robot code itself.

Equal to the per-robot stacks event for event (tests/test_vector_authors.py); the simulator uses them
for ``protocol.rules: authors`` (``factory.vector_factory``). Times are local seconds.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np

from ..authors.esb import AuthorsESB
from ..authors.esi import AuthorsESI
from ..authors.smoothing import SawtoothEwma
from ..authors.stage1 import (ENTROPY_FLOOR, AuthorsAveraging, AuthorsEntropy, AuthorsPureSH, AuthorsSampleAndHold,
                              AuthorsVariance)
from ..base import Action, Broadcast, Protocol, SetTimer
from ..onehot import one_hot
from ..stack import STEP
from .bank import _NEVER, BankEwma, BankTable, StackBank, check_fits, squared_distance, total_disagreement
from .stacks import FastSampleHoldBelief


class BankSawtoothEwma(BankEwma, SawtoothEwma):
    """The authors' ``SawtoothEwma`` (alpha ramp restarting every ``ramp_steps`` predictions) on robot
    ``robot``'s row of ``bank.P``."""


class LiveRowsTable(BankTable):
    """``BankTable`` whose scan copies out the row of *every* live neighbour, by id: the authors read a
    robot heard whose value never arrived as zeros. The stack writes the rows itself and they outlive
    the entries (ESB's and ESI's ``last_state``, kept until a restart)."""

    def _reindex(self) -> None:
        super()._reindex()
        self._lidx = np.array(self._live, dtype=np.intp)

    def scan_live(self, now: float) -> tuple[tuple[int, ...], np.ndarray]:
        """Purge, then (live ids sorted, (K, M) rows of those ids)."""
        self._purge(now)
        return self._live, self._state[self._lidx]

    def rows_of(self, ids) -> np.ndarray:
        """(K, M) rows of ``ids`` (a copy, in the order given)."""
        return self._state[list(ids)]


class ForgettingRowsTable(LiveRowsTable):
    """``LiveRowsTable`` of the authors' Stage-1 stacks, whose values arrive through ``offer_state``: a
    new entry's row is zeroed, since their table forgets an expired robot's value (a robot heard again
    reads zeros until its next value)."""

    def heard(self, now: float, sender: int) -> None:
        """Record that ``sender`` was heard at ``now`` (a new entry's row zeroed); ``BankTable.heard`` otherwise."""
        entry = self._entries.get(sender)
        if entry is None:
            self._state[sender] = 0.0
            self._entries[sender] = [now, -1, _NEVER]
            self._reindex()
        elif now > entry[0]:
            entry[0] = now


class RowStore:
    """ESB's and ESI's ``last_state`` (sender -> last state received) as rows of the bank: zeros for a
    robot that never sent one. Building it empties the rows."""

    def __init__(self, rows: np.ndarray):
        self.rows = rows
        rows[:] = 0.0

    def __setitem__(self, sender: int, state) -> None:
        self.rows[sender] = state

    def __getitem__(self, sender: int) -> np.ndarray:
        return self.rows[sender].copy()

    def get(self, sender: int, default: Any = None) -> np.ndarray:
        """The last state from ``sender``; zeros if none arrived (what the per-robot callers pass as ``default``)."""
        return self[sender]


class HeldRow:
    """A vector attribute of a stack kept in its robot's row of ``bank.held`` (``_held_row``); assigning
    copies into the row, None marks it unset (and reads back as None)."""

    def __set_name__(self, owner, name: str) -> None:
        self._flag = f"_{name}_set"

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        return obj._held_row if getattr(obj, self._flag, False) else None

    def __set__(self, obj, value) -> None:
        if value is None:
            setattr(obj, self._flag, False)
        else:
            obj._held_row[:] = value
            setattr(obj, self._flag, True)


def squared_distances(own: np.ndarray, rows: np.ndarray) -> list[float]:
    """[||own - rows_k||^2 for each row], each as d_0 d_0 + d_1 d_1 + ... (numpy's ``d @ d`` here)."""
    o = own.tolist()
    out = []
    for row in rows.tolist():
        acc = 0.0
        for x, y in zip(o, row):
            d = x - y
            acc += d * d
        out.append(acc)
    return out


def certainty(P: list[float], log_m: float) -> float:
    """``stage1.authors_certainty`` on Python floats: 1 - H(P) / ln M (``log_m``), entries floored at 1e-12."""
    h = 0.0
    for v in P:
        v = max(v, ENTROPY_FLOOR)
        h -= v * math.log(v)
    return 1.0 - h / log_m


class BankedAuthors:
    """Mixin for one of the authors' stacks: P in the bank (``BankSawtoothEwma``), the neighbour table a
    ``TABLE`` (:class:`LiveRowsTable` or :class:`ForgettingRowsTable`) on the robot's rows (keyword
    ``bank``; the rows are reset at construction and at every Started)."""

    TABLE: ClassVar[type] = ForgettingRowsTable

    @classmethod
    def bank_width(cls, n_classes: int) -> int:
        """Values per neighbour the bank holds: M (an I_j or a P_j)."""
        return int(n_classes)

    def __init__(self, robot_id: int, n_classes: int, *, bank: StackBank, **components: Any):
        check_fits(bank, robot_id, n_classes, self.bank_width(int(n_classes)))
        self.bank = bank
        self._held_row = bank.held[int(robot_id)]
        super().__init__(robot_id, n_classes, **components)

    def _reset(self, now: float) -> None:
        self._held_row[:] = 0.0
        super()._reset(now)
        p, r = self.params, self.robot_id
        self.ewma = BankSawtoothEwma(self.bank, r, p.smoothing)
        self.table = self.TABLE(self.bank, r, p.consensus.neighbour_ttl_s)


# --------------------------------------------------------------------------- ESB and ESI


class BankedSampleHold(BankedAuthors):
    """Mixin for ``AuthorsSampleHold`` (ESB, ESI): I in ``bank.held``, ``last_state`` in ``bank.state``,
    the step's s_s and r_s from one copy of the live neighbours' rows."""

    TABLE = LiveRowsTable
    held = HeldRow()

    def _init_components(self, now: float) -> None:
        super()._init_components(now)
        r = self.params.belief
        self.rule = FastSampleHoldBelief(self.n_classes, r.tau, r.rho, r.hyst, r.tau_off, r.rho_off)
        self.last_state = RowStore(self.bank.state[self.robot_id])

    def _measure(self, now: float) -> np.ndarray:
        live, states = self.table.scan_live(now)
        self.live = live
        P = self._P()
        if self.held is None:
            self.held = P
        held = self._held_row
        self.n_i = total_disagreement(held, states)
        self.E = squared_distance(P, held)
        return P


class VectorAuthorsESB(BankedSampleHold, AuthorsESB):
    """``AuthorsESB`` on a bank (the gossip and its timers per robot, as ``AuthorsGossip``; ``_receive``
    is the per-robot one: nine messages in ten are gossip, which an override would only slow down)."""


class VectorAuthorsESI(BankedSampleHold, AuthorsESI):
    """``AuthorsESI`` on a bank (the lanes, tokens and quiet check per robot, as ``authors.ibs``)."""


# --------------------------------------------------------------------------- the Stage-1 stacks


class BankedStage1(BankedAuthors):
    """Mixin for the authors' Stage-1 stacks: a step scans the live neighbours' rows once (``_rows``);
    ``_heard`` reads them."""

    def _init_components(self, now: float) -> None:
        super()._init_components(now)
        self._rows = np.zeros((0, self.n_classes))

    def _on_step(self, now: float) -> list[Action]:
        actions: list[Action] = [SetTimer(STEP, self.params.consensus.step_s)]
        self.live, self._rows = self.table.scan_live(now)
        b = self._rule(now, self._P())
        return actions + [Broadcast(self._share())] + self._set_b(b)

    def _heard(self, now: float, among: tuple[int, ...] | None = None) -> list[np.ndarray]:
        """The last value of each live neighbour scanned this step (or of ``among``), zeros where none arrived."""
        rows = self._rows if among is None else self.table.rows_of(among)
        return list(rows)


class VectorAuthorsSampleAndHold(BankedStage1, AuthorsSampleAndHold):
    """``AuthorsSampleAndHold`` on a bank: I in ``bank.held``; the dropout is the per-robot ``Dropout``."""

    held = HeldRow()

    def _init_components(self, now: float) -> None:
        super()._init_components(now)
        r = self.params.belief
        self.rule = FastSampleHoldBelief(self.n_classes, r.tau, r.rho, r.hyst, r.tau_off, r.rho_off)

    def _rule(self, now: float, P: np.ndarray) -> tuple[bool, ...]:
        if self.held is None:
            self.held = P
        held = self._held_row
        self.kept = self.dropout.keep(self.live)
        self.n_i = sum(squared_distances(held, self.table.rows_of(self.kept)))  # sum(): 0 (an int) when none kept
        self.E = squared_distance(P, held)
        self.fired = self.E >= self.params.trigger.sigma * self.n_i
        if self.fired:
            self.held = P
        return self.rule.update(held, self.n_i)


class VectorAuthorsPureSH(VectorAuthorsSampleAndHold, AuthorsPureSH):
    """``AuthorsPureSH`` on a bank."""


class VectorAuthorsAveraging(BankedStage1, AuthorsAveraging):
    """``AuthorsAveraging`` on a bank: x in ``bank.held``, the one-hop mean numpy's ``mean`` over the
    (1 + K, M) stack of the own P and the live rows (``one_hop_mean``'s array), the counters on floats."""

    x = HeldRow()

    def _rule(self, now: float, P: np.ndarray) -> tuple[bool, ...]:
        r = self.params.belief
        rows = self._rows
        if len(rows):
            stacked = np.empty((len(rows) + 1, self.n_classes))
            stacked[0] = P
            stacked[1:] = rows
            self.x = np.mean(stacked, axis=0)
        else:
            self.x = P
        x = self._held_row.tolist()
        counts = self.counts
        for k, v in enumerate(x):
            if v >= r.ep:
                counts[k] += 1
            elif v < r.off:
                counts[k] = 0
        self.believed = tuple(c >= r.hyst for c in counts)
        on = [k for k in range(self.n_classes) if self.believed[k]]
        return one_hot(max(on, key=lambda k: (x[k], -k)) if on else None, self.n_classes)


class VectorAuthorsEntropy(BankedStage1, AuthorsEntropy):
    """``AuthorsEntropy`` on a bank: the fused P in ``bank.held``; the weighted sum on Python floats (as
    numpy's elementwise operations), its total numpy's ``sum`` of the same (M,) array."""

    fused = HeldRow()

    def _rule(self, now: float, P: np.ndarray) -> tuple[bool, ...]:
        r = self.params.belief
        m = self.n_classes
        log_m = math.log(m)
        total = P.tolist()
        for row in self._rows.tolist():
            w = r.bonus + certainty(row, log_m)
            total = [a + w * b for a, b in zip(total, row)]
        t = np.array(total)
        s = float(t.sum())
        self.fused = np.full(m, 1.0 / m) if s <= 0 else t / s
        w = int(np.argmax(self._held_row))
        return one_hot(w if P[w] > r.gate else None, m)


class VectorAuthorsVariance(BankedStage1, AuthorsVariance):
    """``AuthorsVariance`` on a bank: d is numpy's ``mean`` over the (K, M) array of squared differences
    with the live rows (``mean_square_difference``'s array)."""

    def _rule(self, now: float, P: np.ndarray) -> tuple[bool, ...]:
        r = self.params.belief
        w = int(np.argmax(P))
        self.counts = [c if k == w else 0 for k, c in enumerate(self.counts)]
        rows = self._rows
        if len(rows):
            D = P - rows
            self.d = np.mean(D * D, axis=0)
        else:
            self.d = np.full(self.n_classes, np.nan)
        dw = float(self.d[w])
        if dw <= r.eps:
            self.counts[w] += 1
        elif dw > r.off:
            self.counts[w] = 0
        return one_hot(w if self.counts[w] >= r.hyst else None, self.n_classes)


#: the authors' per-robot stack -> its bank-backed twin
AUTHORS_VECTOR_STACKS: dict[type[Protocol], type[BankedAuthors]] = {
    AuthorsESB: VectorAuthorsESB,
    AuthorsESI: VectorAuthorsESI,
    AuthorsSampleAndHold: VectorAuthorsSampleAndHold,
    AuthorsPureSH: VectorAuthorsPureSH,
    AuthorsAveraging: VectorAuthorsAveraging,
    AuthorsEntropy: VectorAuthorsEntropy,
    AuthorsVariance: VectorAuthorsVariance,
}
