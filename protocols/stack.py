"""What every built-in stack shares: parameters, EWMA, the neighbour table, belief bookkeeping.

A stack is one robot's ``Protocol``. It smooths raw classifier outputs itself (``PredictionReady``
carries p; the stack keeps P), learns its neighbours from what it hears, and runs its rules on
named periodic timers that it re-arms itself. Send ``Started`` first: it arms the timers (and, sent
again, restarts the robot with a fresh state and a new restart count in its sequence numbers).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Callable, ClassVar

import numpy as np

from .base import Action, InternalBeliefChanged, Message, Protocol, ProtocolView, SetTimer, SyncBeliefChanged
from .neighbours import NeighbourTable
from .onehot import zero
from .smoothing import INITS, Ewma
from .wire import SEQ_BOOT_SHIFT

STEP = "step"  #: the consensus step timer (Stage 1 and the trigger run here)


@dataclass(frozen=True)
class StackParams:
    """Every parameter of the built-in stacks, with the authors' values as defaults.

    Times are seconds of local time; probabilities are in [0, 1]; disagreements (rho, rho_off,
    variance_*) are squared probability distances. Each stack reads the ones it uses.
    """

    step_s: float = 0.5  #: consensus step period
    alpha_start: float = 0.05  #: EWMA alpha at the first prediction
    alpha_end: float = 0.4  #: EWMA alpha after the ramp (the constant alpha when alpha_ramp_steps is 0)
    alpha_ramp_steps: int = 150  #: predictions over which alpha ramps linearly; 0 = constant
    ewma_init: str = "zero"  #: 'zero' (authors) or 'first' (P starts at the first prediction)
    sigma: float = 0.02211  #: event-trigger threshold: fire when E_i >= sigma n_i; 0 = every step
    min_interval_s: float = 0.0  #: minimum time between two triggers
    neighbour_ttl_s: float = 3.0  #: a neighbour not heard for this long is forgotten
    tau: float = 0.616  #: Sample-and-Hold on-threshold on max I
    rho: float = 5.76  #: Sample-and-Hold on-threshold on n_i (at most)
    hyst: int = 5  #: qualifying steps before a class turns on (all Stage-1 rules)
    tau_off: float = 0.3  #: Sample-and-Hold: max I below this counts the class down
    rho_off: float = 10.0  #: Sample-and-Hold: n_i above this counts the class down
    avg_on: float = 0.6  #: Averaging: consensus value to qualify
    avg_off: float = 0.4  #: Averaging: consensus value below which the class counts down
    entropy_on: float = 0.5  #: Entropy fusion: support to qualify
    entropy_off: float = 0.3  #: Entropy fusion: support below which the class counts down
    variance_on: float = 0.5  #: Neighbor variance: own P to be a candidate
    variance_off: float = 0.3  #: Neighbor variance: own P below which the class counts down
    variance_max: float = 0.2  #: Neighbor variance: disagreement at most, to qualify
    variance_off_max: float = 0.5  #: Neighbor variance: disagreement above which the class counts down
    gossip_roll_s: float = 0.8  #: Boolean gossip epoch roll period
    gossip_merge_s: float = 0.25  #: Boolean gossip: changes are rebroadcast at most this often
    quiet_check_s: float = 0.4  #: period of the conclusion check (ESB and ESI)
    esb_quiet_s: float = 3.0  #: ESB concludes once its gossip bits are unchanged this long
    ibs_quiet_s: float = 2.0  #: ESI: merged view unchanged this long ...
    ibs_stable_s: float = 1.0  #: ... then the local result stable this long
    ibs_settle_s: float = 0.5  #: IBS: a claim commits no sooner than this after it was made
    ibs_lease_s: float = 2.0  #: IBS: a token held unchanged this long may be taken over
    ibs_forward_s: float = 0.25  #: IBS: news merged from a neighbour is forwarded after this (coalesced)
    min_neighbours: int = 1  #: live neighbours needed to conclude (ESB, ESI)
    anomaly_up: float = 2.0  #: anomaly counter increment per disagreement
    anomaly_down: float = 1.0  #: anomaly counter decrement per agreement
    anomaly_half: float = 10.0  #: anomaly count at which the likelihood is 0.5

    def __post_init__(self) -> None:
        positive = ("step_s", "neighbour_ttl_s", "gossip_roll_s", "gossip_merge_s", "quiet_check_s", "anomaly_half")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0")
        nonneg = (
            "sigma", "min_interval_s", "rho", "rho_off", "variance_max", "variance_off_max", "esb_quiet_s",
            "ibs_quiet_s", "ibs_stable_s", "ibs_settle_s", "ibs_lease_s", "ibs_forward_s", "anomaly_up", "anomaly_down",
        )
        for name in nonneg:
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be >= 0")
        for name in ("alpha_start", "alpha_end"):
            if not 0 < getattr(self, name) <= 1:
                raise ValueError(f"{name} must lie in (0, 1]")
        if int(self.hyst) != self.hyst or self.hyst < 1:
            raise ValueError("hyst must be an integer >= 1")
        if int(self.alpha_ramp_steps) != self.alpha_ramp_steps or self.alpha_ramp_steps < 0:
            raise ValueError("alpha_ramp_steps must be an integer >= 0")
        if int(self.min_neighbours) != self.min_neighbours or self.min_neighbours < 0:
            raise ValueError("min_neighbours must be an integer >= 0")
        if self.ewma_init not in INITS:
            raise ValueError(f"ewma_init must be one of {INITS}")

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def from_kwargs(cls, kwargs: dict[str, Any]) -> "StackParams":
        """Build from keyword arguments; an unknown name is a TypeError that lists the valid ones."""
        unknown = sorted(set(kwargs) - set(cls.names()))
        if unknown:
            raise TypeError(f"unknown protocol parameter(s) {', '.join(unknown)}; valid: {', '.join(cls.names())}")
        return cls(**kwargs)


class Stack(Protocol):
    """Base of the built-in stacks. Subclasses define ``_init_components``, ``_timers``, the timer
    handlers and ``_receive``; this class owns smoothing, the neighbour table, b and s."""

    name: ClassVar[str] = "stack"

    def __init__(self, robot_id: int, n_classes: int, **params: Any):
        super().__init__(robot_id, n_classes)
        if self.n_classes < 2:
            raise ValueError("a stack needs at least 2 behavior classes")
        self.params = StackParams.from_kwargs(params)
        self._boot = -1
        self._reset(0.0)

    # ----------------------------------------------------------------- lifecycle

    def _reset(self, now: float) -> None:
        p = self.params
        self.ewma = Ewma(self.n_classes, p.alpha_start, p.alpha_end, p.alpha_ramp_steps, p.ewma_init)
        self.table = NeighbourTable(p.neighbour_ttl_s)
        self.b = zero(self.n_classes)
        self.s = zero(self.n_classes)
        self._seq = 0
        self._init_components(now)

    def _init_components(self, now: float) -> None:
        """Create the stack's own state (called at construction and at every Started)."""

    def _timers(self) -> list[tuple[str, float]]:
        """(name, period) of the periodic timers Started arms."""
        return [(STEP, self.params.step_s)]

    def _handlers(self) -> dict[str, Callable[[float], list[Action]]]:
        return {STEP: self._on_step}

    def on_start(self, now: float) -> list[Action]:
        """Arm the timers; on a restart, also report that b and s were lost."""
        old_b, old_s = self.b, self.s
        self._boot = (self._boot + 1) % 256
        self._reset(now)
        actions: list[Action] = [SetTimer(name, period) for name, period in self._timers()]
        if any(old_b):
            actions.append(InternalBeliefChanged(self.b))
        if any(old_s):
            actions.append(SyncBeliefChanged(self.s))
        return actions

    # ----------------------------------------------------------------- events

    def on_prediction(self, now: float, p: np.ndarray) -> list[Action]:
        p = np.asarray(p, dtype=float)
        if p.shape != (self.n_classes,) or not np.all(np.isfinite(p)) or np.any(p < 0):
            raise ValueError(f"prediction must be {self.n_classes} finite non-negative values, got {p!r}")
        self.ewma.update(p)
        return []

    def on_timer(self, now: float, name: str) -> list[Action]:
        handler = self._handlers().get(name)
        return handler(now) if handler is not None else []

    def on_message(self, now: float, message: Message) -> list[Action]:
        if message.sender == self.robot_id:
            return []
        self.table.heard(now, message.sender)
        return self._receive(now, message)

    def _on_step(self, now: float) -> list[Action]:
        return [SetTimer(STEP, self.params.step_s)]

    def _receive(self, now: float, message: Message) -> list[Action]:
        return []

    # ----------------------------------------------------------------- helpers

    def _next_seq(self) -> int:
        """A fresh sequence number: restart count in the top 8 bits, a counter below."""
        self._seq += 1
        return (self._boot % 256 << SEQ_BOOT_SHIFT) | (self._seq & ((1 << SEQ_BOOT_SHIFT) - 1))

    def _set_b(self, b: tuple[bool, ...]) -> list[Action]:
        if b == self.b:
            return []
        self.b = b
        return [InternalBeliefChanged(b)]

    def _set_s(self, s: tuple[bool, ...]) -> list[Action]:
        if s == self.s:
            return []
        self.s = s
        return [SyncBeliefChanged(s)]

    def _clear_unsupported_s(self) -> list[Action]:
        """Drop s once the own internal belief no longer supports it."""
        if any(self.s) and not any(x and y for x, y in zip(self.s, self.b)):
            return self._set_s(zero(self.n_classes))
        return []

    # ----------------------------------------------------------------- view

    def _held(self) -> np.ndarray:
        """The vector this stack holds and shares (shown as I)."""
        return np.zeros(self.n_classes)

    def _anomaly(self) -> float:
        return 0.0

    def _extra(self) -> dict[str, Any]:
        return {}

    def view(self) -> ProtocolView:
        P = self.ewma.value
        extra = {"has_prediction": P is not None, "predictions": self.ewma.count}
        extra.update(self._extra())
        return ProtocolView(
            P=np.zeros(self.n_classes) if P is None else P,
            I=np.array(self._held(), dtype=float, copy=True),
            b=np.array(self.b, dtype=bool),
            s=np.array(self.s, dtype=bool),
            anomaly=float(self._anomaly()),
            extra=extra,
        )
