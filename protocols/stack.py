"""What every built-in stack shares: its components' parameters, EWMA, the neighbour table, belief bookkeeping.

A stack is one robot's ``Protocol``. It smooths raw classifier outputs itself (``PredictionReady``
carries p; the stack keeps P), learns its neighbours from what it hears, and runs its rules on
named periodic timers that it re-arms itself. Send ``Started`` first: it arms the timers (and, sent
again, restarts the robot with a fresh state and a new restart count in its sequence numbers).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, ClassVar

import numpy as np

from .base import Action, InternalBeliefChanged, Message, Protocol, ProtocolView, SetTimer, SyncBeliefChanged
from .neighbours import NeighbourTable
from .onehot import zero
from .params import Params, build, check, param
from .smoothing import Ewma, SmoothingParams
from .wire import SEQ_BOOT_SHIFT

STEP = "step"  #: the consensus step timer (Stage 1 and the trigger run here)


@dataclass(frozen=True)
class ConsensusParams:
    """The consensus step and the neighbour table (every built-in stack)."""

    step_s: float = param(0.5, "Consensus step period (authors: 0.5).", "s", gt=0)
    neighbour_ttl_s: float = param(3.0, "A neighbour not heard for this long is forgotten.", "s", gt=0)

    def __post_init__(self) -> None:
        check(self)


class Stack(Protocol):
    """Base of the built-in stacks. Subclasses define ``_init_components``, ``_timers``, the timer
    handlers and ``_receive``; this class owns smoothing, the neighbour table, b and s.

    ``COMPONENTS`` names the parameter dataclass of every component the stack reads; the stack takes
    one keyword argument per component (an instance, or a mapping of some of its fields), and
    ``self.params.<component>`` holds it. Naming a component the stack does not read is a TypeError.
    """

    name: ClassVar[str] = "stack"
    COMPONENTS: ClassVar[dict[str, type]] = {"consensus": ConsensusParams, "smoothing": SmoothingParams}

    def __init__(self, robot_id: int, n_classes: int, **components: Any):
        super().__init__(robot_id, n_classes)
        if self.n_classes < 2:
            raise ValueError("a stack needs at least 2 behavior classes")
        self.params = self.make_params(components)
        self._boot = -1
        self._reset(0.0)

    @classmethod
    def make_params(cls, components: dict[str, Any]) -> Params:
        """The stack's parameters from component name -> instance or mapping (missing ones default).

        Raises TypeError naming a component this stack does not read, or an unknown parameter."""
        unread = sorted(set(components) - set(cls.COMPONENTS))
        if unread:
            raise TypeError(
                f"stack {cls.name} does not read {', '.join(unread)}; it reads {', '.join(cls.COMPONENTS)}"
            )
        return Params({name: build(kind, components.get(name), name) for name, kind in cls.COMPONENTS.items()})

    # ----------------------------------------------------------------- lifecycle

    def _reset(self, now: float) -> None:
        p = self.params
        self.ewma = Ewma.from_params(self.n_classes, p.smoothing)
        self.table = NeighbourTable(p.consensus.neighbour_ttl_s)
        self.b = zero(self.n_classes)
        self.s = zero(self.n_classes)
        self._seq = 0
        self._init_components(now)

    def _init_components(self, now: float) -> None:
        """Create the stack's own state (called at construction and at every Started)."""

    def _timers(self) -> list[tuple[str, float]]:
        """(name, period) of the periodic timers Started arms."""
        return [(STEP, self.params.consensus.step_s)]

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
        return [SetTimer(STEP, self.params.consensus.step_s)]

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
