"""Protocol names, ``module:Class`` references, and the ``make_stack`` factory the kernel calls."""

from __future__ import annotations

import importlib
from typing import Any, Mapping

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


def canonical_name(name: str) -> str:
    """Lower-case, '-' as '_', aliases resolved (a ``module:Class`` reference is returned unchanged)."""
    if ":" in name:
        return name.strip()
    key = name.strip().lower().replace("-", "_")
    return ALIASES.get(key, key)


def resolve(name: str) -> type[Protocol]:
    """The protocol class for a built-in name or a ``module:Class`` reference.

    Raises ``LookupError`` with a one-line reason (unknown name, module not importable, no such
    class, not a Protocol subclass).
    """
    key = canonical_name(name)
    if ":" not in key:
        if key not in STACKS:
            raise LookupError(f"unknown protocol {name!r}; built-in: {', '.join(STACKS)} (or module:Class)")
        return STACKS[key]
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
    """Build one robot's protocol from a config: ``{"stack": name, <component>: {...}, ..., "params": {...}}``.

    ``stack`` is a built-in name or ``module:Class`` (default ``esb``). Built-in stacks, and user
    subclasses of ``Stack``, receive every other key as a component's parameters (``Stack.COMPONENTS``:
    ``{"trigger": {"sigma": 0.0}}``) plus ``params``; any other ``Protocol`` class receives ``params``
    only. A component the stack does not read, or an unknown parameter, raises ``TypeError``; bad
    values ``ValueError``; unknown names ``LookupError``.
    """
    data = _as_dict(config)
    name = data.pop("stack", DEFAULT_STACK)
    extra = dict(data.pop("params", None) or {})
    cls = resolve(str(name))
    kwargs = {**data, **extra} if issubclass(cls, Stack) else extra
    return cls(int(robot_id), int(n_classes), **kwargs)
