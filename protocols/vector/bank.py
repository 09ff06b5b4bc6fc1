"""Array-backed state of every robot's Stage-1 parts: EWMA, neighbour table, event trigger.

A :class:`StackBank` holds, for the N robots of one run, one row per robot of a struct of arrays:
the smoothed prediction P (N, M), the held state I (N, M) and the held states of the neighbour
tables as a dense robots x robots x M array (entry [i, j] is the state I_j robot i last stored from
robot j; the bookkeeping beside it, heard time, sequence number and arrival time, is a few Python
numbers per neighbour that every message updates, kept in each robot's table). The per-robot views
below (:class:`BankEwma`, :class:`BankTable`, :class:`BankTrigger`) have the API of the per-robot
classes (``smoothing.Ewma``, ``neighbours.NeighbourTable``, ``trigger.EventTrigger``) and the same
rules, on their robot's rows. The periodic rules (``periodic``: averaging, entropy fusion, neighbour
variance) keep the vector they show (x_i, the support, the shared P_i) in ``held`` and the values heard
from their neighbours in ``state`` (``width`` values each: M, or 2 for entropy fusion's (k_j, c_j)).

Robots step at their own (local, jittered) times, so a step stays one robot's: one purge check and one
copy of its live neighbours' states out of its rows, then the sums, instead of a Python loop over
neighbour objects and numpy calls per neighbour. Every float is computed by the same IEEE operations
in the same order as the per-robot classes (tests/test_vector_stacks.py): the sum over neighbours
runs in ascending id order from 0.0, and each ||x||^2 is x_0 x_0 + x_1 x_1 + ... (what the per-robot
``d @ d`` computes; the test checks that too). Times are the robot's local seconds, as everywhere in
``protocols``. The hysteresis counts stay per robot (``HysteresisCounter``, M Python ints): as a numpy
row the counter step measured 2.3x slower.

Memory: about 8 W N^2 bytes (W = M or 2; 24 MB at 1000 robots, M = 3); :func:`bank_bytes` tells.
"""

from __future__ import annotations

import numpy as np

from ..smoothing import Ewma, SmoothingParams
from ..trigger import EventTrigger

_NEVER = float("-inf")


def bank_bytes(n_robots: int, n_classes: int, width: int | None = None) -> int:
    """Bytes a :class:`StackBank` of ``n_robots`` robots, ``n_classes`` classes and neighbour values of
    ``width`` (default ``n_classes``) allocates."""
    n, m = int(n_robots), int(n_classes)
    w = m if width is None else int(width)
    return n * n * 8 * w + n * m * (8 + 8)


def check_fits(bank: "StackBank", robot_id: int, n_classes: int, width: int) -> None:
    """ValueError unless robot ``robot_id`` with ``n_classes`` classes and ``width`` values per neighbour
    has rows in ``bank``."""
    if int(n_classes) != bank.n_classes or not 0 <= int(robot_id) < bank.n_robots or bank.width != width:
        raise ValueError(f"robot {robot_id} with {n_classes} classes and {width} values per neighbour does not "
                         f"fit a bank of {bank.n_robots} robots x {bank.n_classes} classes x {bank.width} values")


class StackBank:
    """Stage-1 state of ``n_robots`` robots with ``n_classes`` classes, one row per robot; each
    neighbour's stored value has ``width`` entries (default ``n_classes``: a held state I_j, an x_j, a
    P_j; 2 for entropy fusion's (k_j, c_j))."""

    def __init__(self, n_robots: int, n_classes: int, width: int | None = None):
        n, m = int(n_robots), int(n_classes)
        w = m if width is None else int(width)
        if n < 1 or m < 2 or w < 1:
            raise ValueError("a bank needs at least 1 robot, 2 classes and 1 value per neighbour")
        self.n_robots, self.n_classes, self.width = n, m, w
        self.P = np.zeros((n, m))  #: smoothed prediction P_i
        self.held = np.zeros((n, m))  #: held state I_i (or x_i, the support, the shared P_i)
        self.state = np.zeros((n, n, w))  #: [i, j]: the last value (I_j, ...) that i stored from j


def sum_squares(D: np.ndarray) -> np.ndarray:
    """Row-wise ||D_k||^2 of a (K, M) array, as D_k0 D_k0 + D_k1 D_k1 + ... in class order."""
    acc = D[:, 0] * D[:, 0]
    for c in range(1, D.shape[1]):
        acc += D[:, c] * D[:, c]
    return acc


class BankEwma(Ewma):
    """``smoothing.Ewma`` on robot ``robot``'s row of ``bank.P`` (building it resets the row)."""

    def __init__(self, bank: StackBank, robot: int, p: SmoothingParams):
        super().__init__(bank.n_classes, p.alpha_start, p.alpha_end, p.ramp_steps, p.init)
        self._row = bank.P[robot]
        self._row[:] = 0.0
        self._has = p.init == "zero"

    @property
    def value(self) -> np.ndarray | None:
        """The smoothed vector P (a copy), or None before the first prediction under init 'first'."""
        return self._row.copy() if self._has else None

    def update(self, p: np.ndarray) -> np.ndarray:
        """Fold in one prediction ``p`` (shape (M,)) and return the new P (a copy)."""
        p = np.asarray(p, dtype=float)
        if p.shape != (self.n_classes,):
            raise ValueError(f"prediction has shape {p.shape}, expected ({self.n_classes},)")
        row = self._row
        if not self._has:
            row[:] = p
            self._has = True
        else:
            row[:] = row + self.alpha() * (p - row)
        self.count += 1
        return row.copy()


class BankTable:
    """``neighbours.NeighbourTable`` whose held states are robot ``robot``'s rows of ``bank.state``.

    Per neighbour it keeps [heard_s, seq, state_s] (as ``Neighbour``: seq -1 and state_s -inf until a
    state arrives) in a dict, which a message updates in a few Python operations; the states live in
    the bank, so a step copies its live neighbours' states out in one indexing. Members are kept
    sorted, with the ids holding a state as an index array; entries expire exactly when the per-robot
    table would purge them (at ``live``, ``states``, ``disagreement`` and ``scan``, when
    ``now - heard_s >= ttl_s``).
    """

    def __init__(self, bank: StackBank, robot: int, ttl_s: float):
        if ttl_s <= 0:
            raise ValueError("neighbour ttl must be > 0 s")
        self.ttl_s = float(ttl_s)
        self.robot = int(robot)
        self._state = bank.state[robot]
        self._entries: dict[int, list] = {}
        self._reindex()

    def _reindex(self) -> None:
        members = sorted(self._entries)
        self._live = tuple(members)
        self._sidx = np.array([j for j in members if self._entries[j][2] > _NEVER], dtype=np.intp)

    def heard(self, now: float, sender: int) -> None:
        """Record that ``sender`` was heard at ``now``."""
        entry = self._entries.get(sender)
        if entry is None:
            self._entries[sender] = [now, -1, _NEVER]
            self._reindex()
        elif now > entry[0]:
            entry[0] = now

    def offer_state(self, now: float, sender: int, seq: int, state) -> bool:
        """Store ``state`` (I_j, M values) unless a newer one from ``sender`` is held; True if stored."""
        self.heard(now, sender)
        entry = self._entries[sender]
        if seq > entry[1] or now - entry[2] >= self.ttl_s:
            self._state[sender] = state
            first = entry[2] == _NEVER
            entry[1], entry[2] = int(seq), now
            if first:
                self._reindex()
            return True
        return False

    def _purge(self, now: float) -> None:
        ttl = self.ttl_s
        dead = [j for j, e in self._entries.items() if now - e[0] >= ttl]
        if dead:
            for j in dead:
                del self._entries[j]
            self._reindex()

    def scan(self, now: float) -> tuple[tuple[int, ...], np.ndarray]:
        """Purge, then (live ids sorted, (K, M) held states of the live neighbours that sent one, by id)."""
        self._purge(now)
        return self._live, self._state[self._sidx]

    def live(self, now: float) -> list[int]:
        """Ids heard within ``ttl_s`` seconds, sorted."""
        self._purge(now)
        return list(self._live)

    def states(self, now: float) -> dict[int, np.ndarray]:
        """Last held state of every live neighbour that has sent one (copies)."""
        self._purge(now)
        return {j: self._state[j].copy() for j in self._sidx.tolist()}

    def disagreement(self, now: float, own: np.ndarray | None) -> float:
        """n_i = sum over live neighbours of ||own - I_j||^2 (0 when ``own`` is None or nobody is known)."""
        self._purge(now)
        return 0.0 if own is None else total_disagreement(own, self._state[self._sidx])

    def clear(self) -> None:
        self._entries.clear()
        self._reindex()


def total_disagreement(own: np.ndarray, states: np.ndarray) -> float:
    """sum_k ||own - states_k||^2 over the rows of ``states`` (K, M), in row order from 0.0, each
    ||x||^2 as x_0 x_0 + x_1 x_1 + ... (as ``NeighbourTable.disagreement``). The rows come out of the
    bank in one copy; the arithmetic is on Python floats, which for the few neighbours a robot has
    (K ~ 6, M = 3) costs a quarter of the same operations as numpy calls (measured)."""
    total = 0.0
    if len(states):
        o = own.tolist()
        if len(o) == 3:
            o0, o1, o2 = o
            for s0, s1, s2 in states.tolist():
                d0, d1, d2 = o0 - s0, o1 - s1, o2 - s2
                total += d0 * d0 + d1 * d1 + d2 * d2
        else:
            for row in states.tolist():
                d = o[0] - row[0]
                acc = d * d
                for c in range(1, len(o)):
                    d = o[c] - row[c]
                    acc += d * d
                total += acc
    return total


def squared_distance(a: np.ndarray, b: np.ndarray) -> float:
    """||a - b||^2 as d_0 d_0 + d_1 d_1 + ... on Python floats (``trigger.self_disagreement``'s value)."""
    acc = 0.0
    for x, y in zip(a.tolist(), b.tolist()):
        d = x - y
        acc += d * d
    return acc


class BankTrigger(EventTrigger):
    """``trigger.EventTrigger`` holding I_i in robot ``robot``'s row of ``bank.held``, E_i on Python floats."""

    _distance = staticmethod(squared_distance)

    def __init__(self, bank: StackBank, robot: int, sigma: float = 0.02211, min_interval_s: float = 0.0):
        super().__init__(sigma, min_interval_s)
        self._row = bank.held[robot]
        self._row[:] = 0.0

    def _hold(self, P: np.ndarray) -> np.ndarray:
        """Copy ``P`` into the robot's row of the bank; that row is the held state."""
        self._row[:] = P
        return self._row
