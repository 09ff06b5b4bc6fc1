"""Which bank-backed twin runs a scenario's built-in stack: ``vector_factory`` builds every robot's
stack on one new :class:`~.bank.StackBank`, for our rules (``stacks.VECTOR_STACKS``) and the authors'
(``authors.AUTHORS_VECTOR_STACKS``); None for a stack without a twin (a user ``module:Class``)."""

from __future__ import annotations

from typing import Any, Callable, Mapping

from ..base import Protocol
from ..registry import DEFAULT_RULES, DEFAULT_STACK, _as_dict, resolve
from .authors import AUTHORS_VECTOR_STACKS
from .bank import StackBank
from .stacks import VECTOR_STACKS

#: per-robot built-in stack (either rule set) -> its bank-backed twin
TWINS: dict[type[Protocol], type] = {**VECTOR_STACKS, **AUTHORS_VECTOR_STACKS}


def vector_factory(config: Mapping[str, Any] | Any, n_robots: int, n_classes: int) -> Callable[[int], Protocol] | None:
    """``factory(robot)`` building robot ``robot``'s bank-backed stack (all on one new bank), as
    ``make_stack(config, robot, n_classes)`` would build the per-robot one; None when ``config`` names
    a stack with no bank-backed twin (a user ``module:Class``). The factory's ``bank`` is the bank."""
    data = _as_dict(config)
    name = str(data.pop("stack", DEFAULT_STACK))
    rules = str(data.pop("rules", DEFAULT_RULES))
    extra = dict(data.pop("params", None) or {})
    if ":" in name:
        return None
    cls = TWINS.get(resolve(name, rules))
    if cls is None:
        return None
    bank = StackBank(n_robots, n_classes, cls.bank_width(int(n_classes)))
    kwargs = {**data, **extra}

    def factory(robot: int) -> Protocol:
        return cls(int(robot), int(n_classes), bank=bank, **kwargs)

    factory.bank = bank  # type: ignore[attr-defined]
    return factory
