"""The authors' Stage-1 rules and PureSH (stage1/Puresh.py, averaging.py, entropy.py, neighborv.py), rule for rule.

Each authors' node runs one callback per robot every 0.5 s (our ``step`` timer) and publishes the
robot's belief b every 0.8 s on a topic nobody reads (``roll_epoch``; our ``belief.publish`` timer
and ``belief`` message, kept because it is traffic). The authors read the robots in range from
ground-truth positions and their neighbours' smoothed predictions P_j directly, with no messages; a
protocol here sees only what it hears, so every stack broadcasts what its rule reads from the others
at every step (``prediction``: P; PureSH and Sample-and-Hold: ``state``, the held I, which the
authors also publish every step) and uses the last value heard from each robot heard within
``neighbour_ttl_s``. A robot heard whose value never arrived counts as zeros, as the authors'
default message does. P is the authors' EWMA (``smoothing.SawtoothEwma``), zero until the first
prediction, and every rule runs on it from the first step.

* ``AuthorsSampleAndHold`` / ``AuthorsPureSH`` (``puresh_algorithm``, ``binary_state``): the first step
  sets I = P. n_i = sum_j ||I - I_j||^2 over a random subset of the neighbours (``dropout.Dropout``), with the
  held I from *before* the sample; the trigger fires when ||P - I||^2 >= sigma n_i, so at n_i = 0 it
  fires at every step; the counter rule then runs on (the new I, that n_i). PureSH: s = b.
* ``AuthorsAveraging`` (``consensus_metro``): x = the mean of the own P and the neighbours' P (one hop);
  per class, independently, count_k += 1 when x_k >= ep, count_k = 0 when x_k < off, and the class is
  believed while count_k >= hyst: several classes can be believed at once, and with hyst = 0 (the
  node's default) every class always is. b reports the believed class with the largest x
  (ties: the lower index); the ``authors_belief_single`` invariant reports a step where the authors'
  rule believes more than one class.
* ``AuthorsEntropy`` (``consensus_entropy``): p = normalise(P_i + sum_j (bonus + c_j) P_j), c_j = 1 -
  H(P_j) / ln M on the un-normalised P_j (entries floored at 1e-12 inside the logarithm); b = one-hot
  of argmax p when the own, un-normalised P_i at that class exceeds ``gate``, else empty. No counter.
* ``AuthorsVariance`` (``consensus_variance``, ``binary_state``): w = argmax of the own P; every other
  count is reset at each step; d_w = the *mean* over the neighbours of (P_iw - P_jw)^2 (NaN with no
  neighbour, which leaves the count as it is); count_w += 1 when d_w <= eps, count_w = 0 when d_w > off;
  b = one-hot(w) while count_w >= hyst.

Parameters default to the values the authors' experiment script passes (tests/robot_vs_radius.py)
where the node reads them, else to the node's declared or hard-coded value (docs/protocols.md,
"Differences from the authors' code", lists every difference from our rules).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..base import Action, Broadcast, Message, SetTimer
from ..belief.sample_hold import SampleHoldBelief, SampleHoldParams
from ..belief.variance import PredictionMessage
from ..onehot import one_hot, zero
from ..params import check, param
from ..stack import STEP
from ..stacks import sync_is_internal
from ..stage1 import held_state_only_at_triggers, no_sync_belief
from ..trigger import StateMessage
from ..wire import bits_bytes, f32
from .dropout import Dropout, DropoutParams
from .smoothing import AuthorsStack

PUBLISH = "belief.publish"  #: the timer of the authors' periodic belief publication
ENTROPY_FLOOR = 1e-12  #: the authors' floor of an entry inside the entropy's logarithm


# --------------------------------------------------------------------------- parameters


@dataclass(frozen=True)
class PublishParams:
    """The authors' periodic publication of b (``roll_epoch``; no node reads it)."""

    belief_s: float = param(0.8, "b is broadcast this often (authors: 0.8).", "s", gt=0, le=3600)

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class AuthorsTriggerParams:
    """The authors' event trigger: sample when ||P - I||^2 >= sigma n_i (n_i = 0 fires every step)."""

    sigma: float = param(0.02211, "Sample when E_i >= sigma n_i, n_i taken before the sample (authors: 0.02211).", ge=0, le=1e6)

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class AuthorsAveragingParams:
    """The authors' averaging belief rule: independent per-class counters on the one-hop mean."""

    ep: float = param(0.1, "Mean P to count a class up (authors' parameter ep: 0.1).", "probability", ge=0, le=1)
    off: float = param(0.4, "Mean P below which a class's count resets to 0 (authors: 0.4, hard-coded).", "probability", ge=0, le=1)
    hyst: int = param(0, "Count at which a class is believed; 0 believes every class (authors' parameter hy: 0).", "steps",
                      ge=0, le=1_000_000)

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class AuthorsEntropyParams:
    """The authors' entropy fusion: certainty-weighted neighbour P, gated on the own P, no counter."""

    bonus: float = param(0.2, "Added to each neighbour's certainty as its weight (authors: 0.2, hard-coded).", ge=0, le=1e6)
    gate: float = param(0.5, "The own un-normalised P at the fused argmax must exceed this (authors: 0.5, hard-coded).",
                        "probability", ge=0, le=1)

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class AuthorsVarianceParams:
    """The authors' neighbour variance: mean squared difference at argmax of the own P, reset counter."""

    eps: float = param(0.012, "Disagreement at most this counts up (authors' script: 0.012).", "squared probability", ge=0, le=1e6)
    off: float = param(0.15, "Disagreement above this resets the count (authors: 0.15, hard-coded).", "squared probability",
                       ge=0, le=1e6)
    hyst: int = param(19, "Count at which the class is believed (authors' script: 19.63, read as an integer).", "steps",
                      ge=0, le=1_000_000)

    def __post_init__(self) -> None:
        check(self)


# --------------------------------------------------------------------------- messages


@dataclass(frozen=True)
class BeliefMessage(Message):
    """A robot's belief b, published every 0.8 s as the authors do. Size: header + packed M bits."""

    bits: tuple[bool, ...] = ()
    kind: ClassVar[str] = "belief"

    def size_bytes(self) -> int:
        return self.HEADER_BYTES + bits_bytes(len(self.bits))


# --------------------------------------------------------------------------- the rules, as functions


def one_hop_mean(P: np.ndarray, heard: list[np.ndarray]) -> np.ndarray:
    """The authors' one-hop average: the mean of the own P and every neighbour's P."""
    return np.mean(np.vstack([P, *heard]), axis=0) if heard else np.array(P, dtype=float, copy=True)


def authors_certainty(P: np.ndarray) -> float:
    """1 - H(P) / ln M, H over the entries as given (not normalised), each floored at 1e-12."""
    h = 0.0
    for v in np.asarray(P, dtype=float):
        v = max(float(v), ENTROPY_FLOOR)
        h -= v * math.log(v)
    return 1.0 - h / math.log(len(P))


def entropy_fusion(P: np.ndarray, heard: list[np.ndarray], bonus: float) -> np.ndarray:
    """normalise(P + sum_j (bonus + c_j) P_j); uniform when the sum is not positive."""
    total = np.array(P, dtype=float, copy=True)
    for Pj in heard:
        total = total + (bonus + authors_certainty(Pj)) * np.asarray(Pj, dtype=float)
    s = float(total.sum())
    return np.full(len(total), 1.0 / len(total)) if s <= 0 else total / s


def mean_square_difference(P: np.ndarray, heard: list[np.ndarray]) -> np.ndarray:
    """Per class, the mean over the neighbours of (P_k - P_jk)^2; NaN with no neighbour."""
    if not heard:
        return np.full(len(P), np.nan)
    d = np.vstack([np.asarray(P, dtype=float) - np.asarray(Pj, dtype=float) for Pj in heard])
    return np.mean(d * d, axis=0)


# --------------------------------------------------------------------------- invariants


def finding(invariant, why: str):
    """One of our invariants, checked on an authors' stack: its violation message names the authors' rule behind it."""

    def check(proto, now, before, after, event, actions) -> str | None:
        reason = invariant(proto, now, before, after, event, actions)
        return None if reason is None else f"{reason} (authors' rule: {why})"

    check.__name__ = invariant.__name__
    check.__doc__ = f"{invariant.__doc__ or invariant.__name__} Violated by the authors' rule: {why}."
    return check


def authors_belief_single(proto, now, before, after, event, actions) -> str | None:
    """The rule believes at most one class at a time (a belief is one-hot or empty)."""
    believed = [k for k, x in enumerate(after.extra.get("believed", ())) if x]
    if len(believed) <= 1:
        return None
    return (f"the authors' per-class counters believe classes {believed} at once (counts {list(after.extra['counts'])}); "
            f"b shows the one with the largest mean, class {int(np.argmax(after.b))}")


FIRST_STEP = "the first step sets I = P even when sigma n_i > 0 keeps the trigger from firing"


# --------------------------------------------------------------------------- stacks


class _AuthorsStage1(AuthorsStack):
    """Shared by the authors' Stage-1 stacks: the step and publication timers, the last value heard per robot."""

    SYNCHRONIZES = False
    MESSAGE: ClassVar[type[Message]] = PredictionMessage

    def _init_components(self, now: float) -> None:
        self.live: tuple[int, ...] = ()

    def _timers(self) -> list[tuple[str, float]]:
        return [(STEP, self.params.consensus.step_s), (PUBLISH, self.params.publish.belief_s)]

    def _handlers(self):
        return {STEP: self._on_step, PUBLISH: self._on_publish}

    def _on_publish(self, now: float) -> list[Action]:
        return [SetTimer(PUBLISH, self.params.publish.belief_s), Broadcast(BeliefMessage(self.robot_id, tuple(self.b)))]

    def _P(self) -> np.ndarray:
        P = self.ewma.value
        return np.zeros(self.n_classes) if P is None else P

    def _heard(self, now: float, among: tuple[int, ...] | None = None) -> list[np.ndarray]:
        """The last value heard from each live neighbour (or from ``among``), zeros where none arrived."""
        states = self.table.states(now)
        ids = self.live if among is None else among
        return [states[j] if j in states else np.zeros(self.n_classes) for j in ids]

    def _values(self, message: Message) -> tuple[float, ...] | None:
        return message.P if isinstance(message, PredictionMessage) else None

    def _receive(self, now: float, message: Message) -> list[Action]:
        values = self._values(message)
        if values is not None and len(values) == self.n_classes:
            self.table.offer_state(now, message.sender, message.seq, values)
        return []

    def _share(self) -> Message:
        return PredictionMessage(sender=self.robot_id, seq=self._next_seq(), P=f32(self._P()))

    def _on_step(self, now: float) -> list[Action]:
        actions: list[Action] = [SetTimer(STEP, self.params.consensus.step_s)]
        self.live = tuple(self.table.live(now))
        b = self._rule(now, self._P())
        return actions + [Broadcast(self._share())] + self._set_b(b)

    def _rule(self, now: float, P: np.ndarray) -> tuple[bool, ...]:
        raise NotImplementedError


class AuthorsSampleAndHold(_AuthorsStage1):
    """The authors' Sample-and-Hold (Puresh.py) with no Stage 2; sends its held state every step."""

    name: ClassVar[str] = "authors:sample_hold"
    COMPONENTS = {**AuthorsStack.COMPONENTS, "trigger": AuthorsTriggerParams, "belief": SampleHoldParams,
                  "dropout": DropoutParams, "publish": PublishParams}
    INVARIANTS = (finding(held_state_only_at_triggers, FIRST_STEP), no_sync_belief)

    def _init_components(self, now: float) -> None:
        super()._init_components(now)
        r = self.params.belief
        self.rule = SampleHoldBelief(self.n_classes, r.tau, r.rho, r.hyst, r.tau_off, r.rho_off)
        self.dropout = Dropout(self.params.dropout.seed, self.robot_id)
        self.held: np.ndarray | None = None
        self.kept: tuple[int, ...] = ()
        self.fired = False
        self.E = 0.0
        self.n_i = 0.0

    def _values(self, message: Message) -> tuple[float, ...] | None:
        return message.state if isinstance(message, StateMessage) else None

    def _share(self) -> Message:
        return StateMessage(sender=self.robot_id, seq=self._next_seq(), state=f32(self._held()))

    def _rule(self, now: float, P: np.ndarray) -> tuple[bool, ...]:
        if self.held is None:
            self.held = P.copy()
        self.kept = self.dropout.keep(self.live)
        self.n_i = sum(float((self.held - x) @ (self.held - x)) for x in self._heard(now, self.kept))
        self.E = float((P - self.held) @ (P - self.held))
        self.fired = self.E >= self.params.trigger.sigma * self.n_i
        if self.fired:
            self.held = P.copy()
        return self.rule.update(self.held, self.n_i)

    def _held(self) -> np.ndarray:
        return np.zeros(self.n_classes) if self.held is None else self.held

    def _extra(self) -> dict[str, Any]:
        return {"fired": self.fired, "E": self.E, "n_i": self.n_i, "counts": tuple(self.rule.counter.counts),
                "live": self.live, "kept": self.kept}


class AuthorsPureSH(AuthorsSampleAndHold):
    """The authors' PureSH (Puresh.py): their Sample-and-Hold with s = b."""

    name: ClassVar[str] = "authors:pure_sh"
    SYNCHRONIZES = True
    INVARIANTS = (finding(held_state_only_at_triggers, FIRST_STEP), sync_is_internal)

    def _set_b(self, b: tuple[bool, ...]) -> list[Action]:
        return super()._set_b(b) + self._set_s(b)


class AuthorsAveraging(_AuthorsStage1):
    """The authors' averaging (averaging.py): one-hop mean of P, independent per-class counters."""

    name: ClassVar[str] = "authors:averaging"
    COMPONENTS = {**AuthorsStack.COMPONENTS, "belief": AuthorsAveragingParams, "publish": PublishParams}
    INVARIANTS = (no_sync_belief, authors_belief_single)

    def _init_components(self, now: float) -> None:
        super()._init_components(now)
        self.x = np.zeros(self.n_classes)
        self.counts = [0] * self.n_classes
        self.believed = zero(self.n_classes)

    def _rule(self, now: float, P: np.ndarray) -> tuple[bool, ...]:
        r = self.params.belief
        self.x = one_hop_mean(P, self._heard(now))
        for k, v in enumerate(self.x):
            if v >= r.ep:
                self.counts[k] += 1
            elif v < r.off:
                self.counts[k] = 0
        self.believed = tuple(c >= r.hyst for c in self.counts)
        on = [k for k in range(self.n_classes) if self.believed[k]]
        return one_hot(max(on, key=lambda k: (self.x[k], -k)) if on else None, self.n_classes)

    def _held(self) -> np.ndarray:
        return self.x

    def _extra(self) -> dict[str, Any]:
        return {"counts": tuple(self.counts), "believed": self.believed, "live": self.live}


class AuthorsEntropy(_AuthorsStage1):
    """The authors' entropy fusion (entropy.py): b = argmax of the fused P if the own P there exceeds the gate."""

    name: ClassVar[str] = "authors:entropy"
    COMPONENTS = {**AuthorsStack.COMPONENTS, "belief": AuthorsEntropyParams, "publish": PublishParams}
    INVARIANTS = (no_sync_belief,)

    def _init_components(self, now: float) -> None:
        super()._init_components(now)
        self.fused = np.full(self.n_classes, 1.0 / self.n_classes)

    def _rule(self, now: float, P: np.ndarray) -> tuple[bool, ...]:
        r = self.params.belief
        self.fused = entropy_fusion(P, self._heard(now), r.bonus)
        w = int(np.argmax(self.fused))
        return one_hot(w if P[w] > r.gate else None, self.n_classes)

    def _held(self) -> np.ndarray:
        return self.fused

    def _extra(self) -> dict[str, Any]:
        return {"live": self.live}


class AuthorsVariance(_AuthorsStage1):
    """The authors' neighbour variance (neighborv.py): argmax of the own P, mean squared difference, reset counter."""

    name: ClassVar[str] = "authors:variance"
    COMPONENTS = {**AuthorsStack.COMPONENTS, "belief": AuthorsVarianceParams, "publish": PublishParams}
    INVARIANTS = (no_sync_belief,)

    def _init_components(self, now: float) -> None:
        super()._init_components(now)
        self.counts = [0] * self.n_classes
        self.d = np.full(self.n_classes, np.nan)

    def _rule(self, now: float, P: np.ndarray) -> tuple[bool, ...]:
        r = self.params.belief
        w = int(np.argmax(P))
        self.counts = [c if k == w else 0 for k, c in enumerate(self.counts)]
        self.d = mean_square_difference(P, self._heard(now))
        if self.d[w] <= r.eps:
            self.counts[w] += 1
        elif self.d[w] > r.off:
            self.counts[w] = 0
        return one_hot(w if self.counts[w] >= r.hyst else None, self.n_classes)

    def _held(self) -> np.ndarray:
        return self._P()

    def _extra(self) -> dict[str, Any]:
        return {"counts": tuple(self.counts), "d": tuple(float(x) for x in self.d), "live": self.live}


#: The authors' Stage-1 stacks and PureSH, by the canonical names of ``STACKS``.
STAGE1_STACKS = {
    "sample_hold": AuthorsSampleAndHold,
    "pure_sh": AuthorsPureSH,
    "averaging": AuthorsAveraging,
    "entropy": AuthorsEntropy,
    "variance": AuthorsVariance,
}
