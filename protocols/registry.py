"""Protocol names, rule sets (ours, the authors'), ``module:Class`` references, and the ``make_stack`` factory
the kernel calls."""

from __future__ import annotations

import importlib
from typing import Any, Mapping

from .authors import AUTHORS_STACKS
from .base import Protocol
from .stack import Stack
from .stacks import ESB, ESI, PureSH
from .stage1 import Averaging, EntropyFusion, NeighbourVariance, SampleHold

#: Built-in stacks by name.
STACKS: dict[str, type[Protocol]] = {
    "pure_sh": PureSH,
    "esb": ESB,
    "esi": ESI,
    "sample_hold": SampleHold,
    "averaging": Averaging,
    "entropy": EntropyFusion,
    "variance": NeighbourVariance,
}

ALIASES = {"puresh": "pure_sh", "sh": "sample_hold", "neighbour_variance": "variance", "neighbor_variance": "variance"}

DEFAULT_STACK = "esb"

#: The rule sets a built-in stack name can be taken from: ours (``STACKS``) or the authors' (``AUTHORS_STACKS``).
RULES = ("ours", "authors")
DEFAULT_RULES = "ours"


def stacks_for(rules: str = DEFAULT_RULES) -> dict[str, type[Protocol]]:
    """The built-in stacks of one rule set, by canonical name; ``LookupError`` for an unknown rule set."""
    if rules == "ours":
        return STACKS
    if rules == "authors":
        return AUTHORS_STACKS
    raise LookupError(f"unknown rules {rules!r}; expected one of {', '.join(RULES)}")


def missing_variant(name: str, rules: str) -> str:
    """The one-line reason built-in stack ``name`` has no variant under ``rules`` (not ours)."""
    have = ", ".join(stacks_for(rules)) or "none yet"
    return f"stack {name} has no {rules}' variant (stacks with one: {have})"


def canonical_name(name: str) -> str:
    """Lower-case, '-' as '_', aliases resolved (a ``module:Class`` reference is returned unchanged)."""
    if ":" in name:
        return name.strip()
    key = name.strip().lower().replace("-", "_")
    return ALIASES.get(key, key)


def resolve(name: str, rules: str = DEFAULT_RULES) -> type[Protocol]:
    """The protocol class for a built-in name under ``rules`` ('ours' or 'authors'), or a ``module:Class``
    reference (ours only: a user protocol has one rule set, its own).

    Raises ``LookupError`` with a one-line reason (unknown name or rules, no variant under these rules,
    module not importable, no such class, not a Protocol subclass).
    """
    key = canonical_name(name)
    table = stacks_for(rules)
    if ":" not in key:
        if key in table:
            return table[key]
        if key in STACKS:
            raise LookupError(missing_variant(key, rules))
        raise LookupError(f"unknown protocol {name!r}; built-in: {', '.join(STACKS)} (or module:Class)")
    if rules != DEFAULT_RULES:
        raise LookupError(f"rules {rules!r} apply to built-in stacks only, not to {name!r}")
    module_name, _, attr = key.partition(":")
    if not module_name or not attr:
        raise LookupError(f"protocol reference {name!r} must look like module:Class")
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:  # ImportError and anything the module raises on import
        raise LookupError(f"cannot import module {module_name!r}: {exc}") from None
    obj: Any = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise LookupError(f"module {module_name!r} has no attribute {attr!r}")
        obj = getattr(obj, part)
    if not (isinstance(obj, type) and issubclass(obj, Protocol)):
        raise LookupError(f"{name!r} is not a subclass of syncsbc.protocols.base.Protocol")
    return obj


def _as_dict(config: Any) -> dict[str, Any]:
    if isinstance(config, Mapping):
        return dict(config)
    if hasattr(config, "model_dump"):  # a pydantic ProtocolConfig
        return dict(config.model_dump())
    raise TypeError(f"protocol config must be a mapping or a ProtocolConfig, got {type(config).__name__}")


def make_stack(config: Mapping[str, Any] | Any, robot_id: int, n_classes: int) -> Protocol:
    """Build one robot's protocol from a config: ``{"stack": name, "rules": "ours", <component>: {...}, ...,
    "params": {...}}``.

    ``stack`` is a built-in name or ``module:Class`` (default ``esb``); ``rules`` picks our variant of a
    built-in stack (``ours``, the default) or the authors' (``authors``). Built-in stacks, and user
    subclasses of ``Stack``, receive every other key as a component's parameters (``Stack.COMPONENTS``:
    ``{"trigger": {"sigma": 0.0}}``) plus ``params``; any other ``Protocol`` class receives ``params``
    only. A component the stack does not read, or an unknown parameter, raises ``TypeError``; bad
    values ``ValueError``; unknown names ``LookupError``.
    """
    data = _as_dict(config)
    name = data.pop("stack", DEFAULT_STACK)
    rules = data.pop("rules", DEFAULT_RULES)
    extra = dict(data.pop("params", None) or {})
    cls = resolve(str(name), str(rules))
    kwargs = {**data, **extra} if issubclass(cls, Stack) else extra
    return cls(int(robot_id), int(n_classes), **kwargs)
