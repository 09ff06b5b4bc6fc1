"""The bounds table of docs/scenarios.md, generated from the scenario schema and :mod:`.limits`.

Apart from limits.py because it walks the whole Scenario model, which itself validates through limits.
"""

from __future__ import annotations

import typing
from collections import defaultdict
from pathlib import Path
from typing import Any, Iterator

from pydantic import BaseModel

from .limits import ROBOT_INDEX_BOUND, ROBOT_INDICES, bound_of
from .model import Scenario


def _submodels(annotation: Any) -> list[type[BaseModel]]:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return [m for arg in typing.get_args(annotation) for m in _submodels(arg)]


def _is_numeric(annotation: Any) -> bool:
    if annotation in (int, float):
        return True
    return any(_is_numeric(a) for a in typing.get_args(annotation))


def _kind(annotation: Any) -> str:
    text = str(annotation).replace("<class '", "").replace("'>", "").replace("typing.", "")
    return text.replace("NoneType", "null").replace(" | ", " or ")


def rows(cls: type[BaseModel] | None = None, path: str = "", in_protocol: bool = False) -> Iterator[tuple[str, str, str, str]]:
    """(field path, type, default, bound) for every numeric field, in declaration order."""
    if cls is None:
        cls = Scenario
    for name, field in cls.model_fields.items():
        where = f"{path}{name}"
        inside = in_protocol or where == "protocol"
        subs = _submodels(field.annotation)
        if subs:
            for sub in subs:
                tag = sub.model_fields.get("kind") or sub.model_fields.get("model") or sub.model_fields.get("stack")
                rules = sub.model_fields.get("rules")  # a protocol stack under the authors' rules: authors:NAME
                label = where
                if tag is not None and len(subs) > 1:
                    authors = rules is not None and rules.default != "ours"
                    label = f"{where}[{rules.default}:{tag.default}]" if authors else f"{where}[{tag.default}]"
                is_list = typing.get_origin(field.annotation) is list
                yield from rows(sub, f"{label}{'.N' if is_list else ''}.", inside)
            continue
        if _is_numeric(field.annotation):
            default = "required" if field.is_required() else repr(field.get_default(call_default_factory=True))
            bound = ROBOT_INDEX_BOUND if f"{cls.__name__}.{name}" in ROBOT_INDICES else bound_of(cls, name, inside).text()
            yield where, _kind(field.annotation), default.replace("None", "null"), bound


def markdown() -> str:
    """The bounds table of docs/scenarios.md. A field of several protocol stacks is one row when they agree
    on type, default and bounds, and one row per group of stacks otherwise (the stacks named in the row)."""
    lines = ["| field | type | default | bounds |", "|---|---|---|---|"]
    grouped: dict[str, dict[tuple[str, str, str], list[str]]] = defaultdict(dict)
    for where, kind, default, bound in rows():
        label = ""
        if where.startswith("protocol["):
            label, rest = where[len("protocol["):].split("]", 1)
            where = "protocol" + rest
        grouped[where].setdefault((kind, default, bound), [])
        if label and label not in grouped[where][(kind, default, bound)]:
            grouped[where][(kind, default, bound)].append(label)
    for where, variants in grouped.items():
        for (kind, default, bound), stacks in variants.items():
            scope = f" ({', '.join(stacks)})" if len(variants) > 1 and stacks else ""
            lines.append(f"| `{where}`{scope} | {kind} | {default} | {bound} |")
    return "\n".join(lines) + "\n"


BEGIN = "<!-- bounds: generated from the schema by syncsbc.scenario.bounds_table.write_docs(); do not edit -->\n"
END = "<!-- end of bounds -->\n"


def render_into(text: str) -> str:
    """``text`` (docs/scenarios.md) with its bounds table replaced by the current one."""
    if BEGIN not in text or END not in text:
        raise ValueError("docs/scenarios.md lacks the bounds markers")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return head + BEGIN + markdown() + END + tail


def write_docs(path: str | Path | None = None) -> Path:
    """Rewrite the bounds table in docs/scenarios.md (the repository's, by default)."""
    doc = Path(path) if path is not None else Path(__file__).resolve().parents[2] / "docs" / "scenarios.md"
    doc.write_text(render_into(doc.read_text(encoding="utf-8")), encoding="utf-8")
    return doc
