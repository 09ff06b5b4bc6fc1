"""Declaring a protocol component's parameters once: a frozen dataclass whose fields carry their unit,
bounds and description as metadata.

Each component of the built-in stacks (smoothing, trigger, belief rule, gossip, IBS, anomaly, and the
consensus step every stack shares) declares its parameters as such a dataclass beside its code. The
dataclass validates itself (``check``); the scenario's ``protocol`` section is generated from the same
declarations (``syncsbc.scenario.protocol``), so a parameter is added, documented and bounded in one place.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping, TypeVar

T = TypeVar("T")


def param(
    default: Any,
    doc: str,
    unit: str = "",
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    choices: tuple[str, ...] | None = None,
) -> Any:
    """A parameter field: its default, a one-line description, its unit ('s', 'probability', '' for a
    plain number...) and bounds (``gt``/``ge``/``lt``/``le``, or ``choices`` for a string)."""
    meta = {"doc": doc, "unit": unit, "gt": gt, "ge": ge, "lt": lt, "le": le, "choices": choices}
    return dataclasses.field(default=default, metadata=meta)


def meta(field: dataclasses.Field) -> dict[str, Any]:
    """A parameter field's metadata (doc, unit, gt, ge, lt, le, choices)."""
    return dict(field.metadata)


def bounds_text(field: dataclasses.Field) -> str:
    """The field's bounds in words, e.g. 'in (0, 1]', '>= 0', 'one of zero, first'."""
    m = field.metadata
    if m.get("choices"):
        return "one of " + ", ".join(m["choices"])
    lo = "(" if m.get("gt") is not None else "[" if m.get("ge") is not None else None
    hi = ")" if m.get("lt") is not None else "]" if m.get("le") is not None else None
    low = m.get("gt") if m.get("gt") is not None else m.get("ge")
    high = m.get("lt") if m.get("lt") is not None else m.get("le")
    if lo and hi:
        return f"in {lo}{low:g}, {high:g}{hi}"
    if lo:
        return f"{'>' if lo == '(' else '>='} {low:g}"
    if hi:
        return f"{'<' if hi == ')' else '<='} {high:g}"
    return ""


def check(obj: Any) -> None:
    """Raise ValueError ``'name must be ...'`` for the first field of ``obj`` outside its declaration
    (type: an int field takes integers only; bounds; choices)."""
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        m = f.metadata
        if m.get("choices"):
            if value not in m["choices"]:
                raise ValueError(f"{f.name} must be {bounds_text(f)}, got {value!r}")
            continue
        if f.type in (int, "int") and (isinstance(value, bool) or int(value) != value):
            raise ValueError(f"{f.name} must be an integer, got {value!r}")
        ok = (
            (m.get("gt") is None or value > m["gt"])
            and (m.get("ge") is None or value >= m["ge"])
            and (m.get("lt") is None or value < m["lt"])
            and (m.get("le") is None or value <= m["le"])
        )
        if not ok:
            raise ValueError(f"{f.name} must be {bounds_text(f)}, got {value!r}")


def names(cls: type) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls))


def build(cls: type[T], value: T | Mapping[str, Any] | None, component: str = "") -> T:
    """An instance of the parameter dataclass ``cls`` from an instance, a mapping of some of its fields
    (the rest default) or None (all defaults). An unknown field is a TypeError listing the valid ones."""
    if value is None:
        return cls()
    if isinstance(value, cls):
        return value
    if not isinstance(value, Mapping):
        raise TypeError(f"{component or cls.__name__}: expected a mapping of parameters, got {type(value).__name__}")
    unknown = sorted(set(value) - set(names(cls)))
    if unknown:
        where = f"{component}." if component else ""
        raise TypeError(
            f"unknown parameter(s) {', '.join(where + u for u in unknown)}; valid: {', '.join(names(cls))}"
        )
    return cls(**value)


class Params:
    """A stack's parameters: one attribute per component (``params.trigger.sigma``); read-only."""

    def __init__(self, components: Mapping[str, Any]):
        object.__setattr__(self, "_components", dict(components))

    def __getattr__(self, name: str) -> Any:
        components = self.__dict__.get("_components")
        if components is None or name not in components:
            raise AttributeError(f"this stack reads no component {name!r}")
        return components[name]

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("stack parameters are read-only")

    def __reduce__(self) -> tuple[Any, ...]:
        return (Params, (self._components,))

    def __deepcopy__(self, memo: dict[int, Any]) -> "Params":
        return self  # immutable: components are frozen dataclasses

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Params) and self._components == other._components

    __hash__ = None  # type: ignore[assignment]

    def components(self) -> dict[str, Any]:
        """Component name -> its parameter dataclass instance."""
        return dict(self._components)

    def as_dict(self) -> dict[str, dict[str, Any]]:
        """Component name -> {parameter: value}."""
        return {k: dataclasses.asdict(v) for k, v in self._components.items()}

    def __repr__(self) -> str:
        return f"Params({', '.join(f'{k}={v!r}' for k, v in self._components.items())})"
