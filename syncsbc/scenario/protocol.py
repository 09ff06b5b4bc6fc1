"""The ``protocol`` section: which stack each robot runs, and the parameters of the components it reads.

Generated from the protocols' own declarations, so a parameter is declared once: each built-in stack
lists its components (``Stack.COMPONENTS``: consensus, smoothing, trigger, belief, gossip, ibs,
anomaly), each component's parameters are a dataclass beside its code (``syncsbc.protocols.params``
carries their units, bounds and descriptions), and this module turns every dataclass into a section
and every stack into a protocol model holding exactly the components it reads. Each built-in stack has
our variant (``rules: ours``, the default) and may have the authors' (``rules: authors``, from
``syncsbc.protocols.authors``), each with its own components and parameters. The section is a union
told apart by (``stack``, ``rules``); a component or parameter the chosen variant does not read is an
error naming it, and so is ``rules: authors`` for a stack with no authors' variant.

``make_stack(scenario.protocol, robot_id, n_classes)`` builds a robot's stack.
"""

from __future__ import annotations

import dataclasses
import typing
from functools import cache
from typing import Annotated, Any, Literal, Union

from pydantic import ConfigDict, Discriminator, Field, Tag, ValidationError, create_model, field_validator, model_validator
from pydantic.json_schema import SkipJsonSchema
from pydantic_core import PydanticCustomError

from syncsbc.protocols.registry import DEFAULT_RULES, DEFAULT_STACK, RULES, STACKS, canonical_name, missing_variant, stacks_for
from syncsbc.protocols.stack import Stack

from .base import Section

_STACK_DOC = (
    "Built-in stack (pure_sh, esb, esi; Stage-1 only: sample_hold, averaging, entropy, variance), "
    "a user protocol as module:Class, or 'none' (physics only: no classifier, protocol or radio)."
)
_RULES_DOC = (
    "Rule set of the built-in stack: 'ours' (the default) or 'authors' (the reference implementation, rule "
    "for rule, quirks included; docs/protocols.md lists every difference)."
)


def _title(name: str) -> str:
    return "".join(part.capitalize() for part in name.split("_"))


@cache
def component_section(kind: type) -> type[Section]:
    """The scenario section of one parameter dataclass: same fields, defaults, bounds and descriptions."""
    hints = typing.get_type_hints(kind)
    fields: dict[str, Any] = {}
    for f in dataclasses.fields(kind):
        m = f.metadata
        annotation: Any = Literal[m["choices"]] if m.get("choices") else hints[f.name]
        unit = m.get("unit") or ""
        bounds = {k: m[k] for k in ("gt", "ge", "lt", "le") if m.get(k) is not None}
        description = m["doc"] + (f" Unit: {unit}." if unit else "")
        extra = {"unit": unit} if unit else None
        fields[f.name] = (annotation, Field(f.default, description=description, json_schema_extra=extra, **bounds))
    name = kind.__name__.removesuffix("Params")
    return create_model(f"{name}Section", __base__=Section, __doc__=kind.__doc__, **fields)


class _BuiltinProtocol(Section):
    """A built-in stack and the components it reads (subclasses are generated per stack)."""

    STACK: typing.ClassVar[type[Stack]]
    LABEL: typing.ClassVar[str]

    @field_validator("stack", mode="before", check_fields=False)
    @classmethod
    def _canonical(cls, value: Any) -> Any:
        return canonical_name(value) if isinstance(value, str) else value

    @model_validator(mode="wrap")
    @classmethod
    def _unread_keys(cls, data: Any, handler: Any) -> Any:
        return _explained(cls.LABEL, cls.STACK.COMPONENTS, data, handler)

    def components(self) -> dict[str, dict[str, Any]]:
        """Component name -> {parameter: value}, as the stack takes them."""
        return {name: getattr(self, name).model_dump() for name in self.STACK.COMPONENTS}


def _explained(stack: str, components: dict[str, type], data: Any, handler: Any) -> Any:
    """Validate ``data`` with ``handler``; an unknown top-level key is said in the stack's terms."""
    try:
        return handler(data)
    except ValidationError as exc:
        raise ValidationError.from_exception_data(exc.title, [_explain(stack, components, e) for e in exc.errors()]) from None


def _explain(stack: str, components: dict[str, type], err: dict[str, Any]) -> dict[str, Any]:
    detail = {k: err[k] for k in ("type", "loc", "input", "ctx") if k in err}
    if err["type"] != "extra_forbidden" or len(err["loc"]) != 1:
        return detail
    key = str(err["loc"][0])
    reads = ", ".join(components) or "nothing (physics only)"
    if key == "params":
        msg = f"only for module:Class protocols; stack {stack} reads {reads}"
    elif any(key in s.COMPONENTS for rules in RULES for s in stacks_for(rules).values()):
        msg = f"not read by stack {stack}; it reads {reads}"
    else:
        homes = [c for c, kind in components.items() if key in {f.name for f in dataclasses.fields(kind)}]
        hint = f" ({key} is {homes[0]}.{key})" if homes else ""
        msg = f"unknown key; stack {stack} reads {reads}{hint}"
    detail["type"] = PydanticCustomError("not_read", msg)
    detail.pop("ctx", None)
    return detail


@cache
def stack_section(name: str, rules: str = DEFAULT_RULES) -> type[Section]:
    """The protocol model of built-in stack ``name`` under ``rules``: ``stack``, ``rules`` and one section
    per component that variant reads (model ``EsbProtocol``, ``AuthorsEsbProtocol``, ...)."""
    stack = stacks_for(rules)[name]
    fields: dict[str, Any] = {
        "stack": (Literal[name], Field(name, description=_STACK_DOC)),
        "rules": (Literal[rules], Field(rules, description=_RULES_DOC)),
    }
    for component, kind in stack.COMPONENTS.items():
        section = component_section(kind)
        fields[component] = (section, Field(default_factory=section, description=(kind.__doc__ or "").strip()))
    prefix = "" if rules == DEFAULT_RULES else _title(rules)
    label = name if rules == DEFAULT_RULES else f"{name} (rules {rules})"
    model = create_model(
        f"{prefix}{_title(name)}Protocol", __base__=_BuiltinProtocol, __doc__=f"Stack {label}: {(stack.__doc__ or '').strip()}",
        **fields,
    )
    model.STACK = stack
    model.LABEL = label
    return model


class UserProtocol(Section):
    """A user protocol, ``module:Class``, with its keyword arguments."""

    stack: str = Field(description=_STACK_DOC, json_schema_extra={"pattern": "^[^:]+:.+$"})
    params: dict[str, Any] = Field(
        default_factory=dict,
        description="Keyword arguments for the class; for a subclass of Stack, its components ({trigger: {sigma: 0}}).",
    )

    @field_validator("stack")
    @classmethod
    def _reference(cls, value: str) -> str:
        key = canonical_name(value)
        module, _, attr = key.partition(":")
        if not module or not attr:
            raise ValueError(f"protocol reference {value!r} must look like module:Class")
        return key


class NoProtocol(Section):
    """Physics only: no classifier, protocol or radio."""

    stack: Literal["none"] = Field("none", description=_STACK_DOC)

    @field_validator("stack", mode="before")
    @classmethod
    def _lower(cls, value: Any) -> Any:
        return canonical_name(value) if isinstance(value, str) else value

    @model_validator(mode="wrap")
    @classmethod
    def _unread_keys(cls, data: Any, handler: Any) -> Any:
        return _explained("none", {}, data, handler)


class UnknownProtocol(Section):
    """Stands for a stack name that is none of the above, so that the error names ``protocol.stack``."""

    stack: str

    @field_validator("stack")
    @classmethod
    def _unknown(cls, value: str) -> str:
        raise ValueError(f"unknown stack {value!r}; expected one of {', '.join(STACKS)}, none or module:Class")


class UnknownRules(Section):
    """Stands for a built-in stack with rules it has no variant under, so that the error names ``protocol.rules``."""

    model_config = ConfigDict(extra="ignore")

    stack: str = DEFAULT_STACK
    rules: Any = Field(None, validate_default=True)

    @field_validator("rules")
    @classmethod
    def _unknown(cls, value: Any, info: Any) -> Any:
        stack = canonical_name(str(info.data.get("stack", DEFAULT_STACK)))
        if isinstance(value, str) and value in RULES:
            raise ValueError(missing_variant(stack, value))
        raise ValueError(f"must be one of {', '.join(RULES)}, got {value!r}")


#: Protocol model of each built-in stack under our rules, by canonical name.
STACK_SECTIONS: dict[str, type[Section]] = {name: stack_section(name) for name in STACKS}
#: Protocol model of each built-in stack that has an authors' variant, by canonical name.
AUTHORS_SECTIONS: dict[str, type[Section]] = {name: stack_section(name, "authors") for name in stacks_for("authors")}
_SECTIONS = {"ours": STACK_SECTIONS, "authors": AUTHORS_SECTIONS}


def _pick(value: Any) -> str:
    get = value.get if isinstance(value, dict) else lambda key, default: getattr(value, key, default)
    stack, rules = get("stack", DEFAULT_STACK), get("rules", DEFAULT_RULES)
    if not isinstance(stack, str):
        return "UnknownProtocol"
    key = canonical_name(stack)
    if key == "none":
        return "NoProtocol"
    if ":" in key:
        return "UserProtocol"
    if key not in STACK_SECTIONS:
        return "UnknownProtocol"
    sections = _SECTIONS.get(rules) if isinstance(rules, str) else None
    return sections[key].__name__ if sections is not None and key in sections else "UnknownRules"


_MEMBERS = tuple(
    Annotated[m, Tag(m.__name__)] for m in (*STACK_SECTIONS.values(), *AUTHORS_SECTIONS.values(), UserProtocol, NoProtocol)
)
_HIDDEN = tuple(Annotated[m, Tag(m.__name__), SkipJsonSchema()] for m in (UnknownProtocol, UnknownRules))
ProtocolConfig = Annotated[
    Union[(*_MEMBERS, *_HIDDEN)],  # type: ignore[misc]
    Discriminator(_pick),
]


def default_protocol() -> Section:
    """The default section: stack esb, our rules, with the authors' parameters."""
    return STACK_SECTIONS[DEFAULT_STACK]()
