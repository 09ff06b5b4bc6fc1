"""Belief vectors: one-hot or all-zero boolean tuples of length M (the number of behavior classes)."""

from __future__ import annotations

from typing import Iterable


def zero(n_classes: int) -> tuple[bool, ...]:
    """The empty belief: no class asserted."""
    return (False,) * int(n_classes)


def one_hot(k: int | None, n_classes: int) -> tuple[bool, ...]:
    """Class ``k`` asserted alone; ``None`` gives the empty belief."""
    if k is None:
        return zero(n_classes)
    if not 0 <= k < n_classes:
        raise ValueError(f"class {k} out of range for {n_classes} classes")
    return tuple(i == k for i in range(n_classes))


def is_one_hot_or_zero(b: Iterable[bool]) -> bool:
    """True when at most one entry is set."""
    return sum(bool(x) for x in b) <= 1


def which(b: Iterable[bool]) -> int | None:
    """Index of the asserted class, or ``None`` for the empty belief (or an ill-formed one)."""
    on = [i for i, x in enumerate(b) if x]
    return on[0] if len(on) == 1 else None
