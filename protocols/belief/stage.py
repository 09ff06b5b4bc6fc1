"""The Stage-1 component interface: one robot's belief formation, as an object a stack holds.

A stack (``protocols.stage1.BeliefStack``) owns the clock, the radio and the neighbour table; its
Stage-1 component owns the belief rule. Once per consensus step the stack calls ``on_step(now, P)``
with its smoothed prediction P (``None`` before the first prediction) and gets a ``Stage1Step``: the
new internal belief b (``None``: no prediction yet, b unchanged) and whether this step has a value to
share. Sharing is the stack's business: it broadcasts ``message(sender, seq)`` (the component's own
message kind, ``MESSAGE``), or carries ``shared()`` inside a message of its own and hands what it
hears of it to ``offer``. Every message from another robot goes to ``on_message`` first; the
component takes its own kind (returns True) and stores the heard value in the neighbour table.

What a stack may read: ``fired`` (the value this step shares is new: a trigger fired, or every step
for a rule without a trigger), ``live`` (ids of the live neighbours at the last step), ``rule`` (the
belief rule; ``rule.counter`` is its hysteresis counter), ``held()`` (the vector shown as I) and
``extra()`` (the view fields the rule adds).

A component is built with ``(n_classes, params, table, etc=...)``: ``params`` holds (at least) the
components named in its ``COMPONENTS``, ``table`` is the stack's ``NeighbourTable`` (states keyed by
sender), ``etc`` asks for event-triggered communication (share only at trigger instants; a rule
without a trigger shares every step and ignores it).
"""

from __future__ import annotations

from typing import Any, ClassVar, NamedTuple, Sequence

import numpy as np

from ..base import Message
from ..neighbours import NeighbourTable
from ..params import Params


class Stage1Step(NamedTuple):
    """What one consensus step of Stage 1 produced."""

    share: bool  #: the step has a value to share (broadcast ``message`` or piggyback ``shared``)
    b: tuple[bool, ...] | None  #: the new internal belief, one-hot or zero; None before any prediction


class Stage1:
    """Base of the Stage-1 components. Subclasses set the class attributes and implement ``on_step``,
    ``shared``, ``message``, ``held`` and ``_accept`` (and ``_values`` when their message does not
    carry the shared vector as one field).

    Class attributes: ``name`` (the rule), ``COMPONENTS`` (parameter components it reads, name ->
    dataclass; they join the stack's ``COMPONENTS``), ``MESSAGE`` (the kind it shares; its
    ``size_bytes`` is the wire size), ``INVARIANTS`` (invariants every stack holding it adds).
    """

    name: ClassVar[str] = "stage1"
    COMPONENTS: ClassVar[dict[str, type]] = {}
    MESSAGE: ClassVar[type[Message]] = Message
    INVARIANTS: ClassVar[tuple] = ()

    def __init__(self, n_classes: int, params: Params, table: NeighbourTable, *, etc: bool = False):
        self.n_classes = int(n_classes)
        self.params = params
        self.table = table
        self.etc = bool(etc)
        self.fired = False
        self.live: tuple[int, ...] = ()

    # ----------------------------------------------------------------- the step

    def on_step(self, now: float, P: np.ndarray | None) -> Stage1Step:
        """Run the rule once at local time ``now`` (s) on the smoothed prediction ``P``."""
        raise NotImplementedError

    # ----------------------------------------------------------------- what it shares

    def shared(self) -> tuple[float, ...]:
        """The value it shares, as float32 wire values (``()`` when it has nothing yet)."""
        raise NotImplementedError

    def message(self, sender: int, seq: int) -> Message:
        """Its own message carrying ``shared()``, from ``sender`` with sequence number ``seq``."""
        raise NotImplementedError

    # ----------------------------------------------------------------- what it hears

    def on_message(self, now: float, message: Message) -> bool:
        """Store the value a message of its own kind carries; True when ``message`` is of that kind
        (even if malformed and dropped), False for any other kind (the stack's Stage 2 gets it)."""
        if not isinstance(message, self.MESSAGE):
            return False
        values = self._accept(self._values(message))
        if values is not None:
            self.table.offer_state(now, message.sender, message.seq, values)
        return True

    def offer(self, now: float, sender: int, seq: int, values: Sequence[float]) -> bool:
        """Store a shared value that arrived inside another message (as ``shared()`` wrote it);
        returns whether it was well formed and newer than the one held for ``sender``."""
        accepted = self._accept(values)
        return accepted is not None and self.table.offer_state(now, sender, seq, accepted)

    def _values(self, message: Message) -> Sequence[float]:
        """The shared value a message of kind ``MESSAGE`` carries."""
        raise NotImplementedError

    def _accept(self, values: Sequence[float]) -> Any:
        """The value to store for a heard ``values``, or None when it is malformed."""
        raise NotImplementedError

    # ----------------------------------------------------------------- view

    def held(self) -> np.ndarray:
        """The vector the robot holds and shares (a stack's view shows it as I)."""
        raise NotImplementedError

    def extra(self) -> dict[str, Any]:
        """View fields of the rule (``counts``: its hysteresis counts; ``live``)."""
        return {"counts": tuple(self.rule.counter.counts), "live": self.live}


class PeriodicStage1(Stage1):
    """A rule that shares a value every step and forms b from its own P and the values heard from the
    live neighbours (averaging, entropy fusion, neighbour variance). ``etc`` has no effect: there is
    no trigger."""

    def on_step(self, now: float, P: np.ndarray | None) -> Stage1Step:
        """Remember what this step shares (``_remember``), then run the rule on P and the heard values."""
        if P is not None:
            self._remember(P)
        self.live = tuple(self.table.live(now))
        self.fired = P is not None
        if P is None:
            return Stage1Step(False, None)
        return Stage1Step(True, self.rule.update(P, self._heard(now)))

    def _remember(self, P: np.ndarray) -> None:
        """Keep what this step shares, taken from P before the rule runs (nothing by default)."""

    def _heard(self, now: float) -> list[Any]:
        """What the rule needs from the live neighbours: their last shared values."""
        return list(self.table.states(now).values())
