"""Reading scenario files: YAML, includes, ``--set`` overrides, and one-line validation errors."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any, Iterable

import yaml
from pydantic import ValidationError

from ..errors import UserError
from .model import Scenario


def parse_override(text: str) -> tuple[list[str], Any]:
    """Split ``a.b.c=value`` into (["a", "b", "c"], value); the value is read as YAML (so 3, 0.5, true, [1, 2])."""
    if "=" not in text:
        raise UserError(f"override {text!r} must look like key.path=value", source="--set")
    key, raw = text.split("=", 1)
    path = [part for part in key.strip().split(".") if part]
    if not path:
        raise UserError(f"override {text!r} has an empty key", source="--set")
    try:
        value = yaml.safe_load(raw) if raw.strip() else ""
    except yaml.YAMLError as exc:
        raise UserError(f"value of {key!r} is not valid YAML: {exc}", source="--set") from None
    return path, value


def apply_override(data: dict, path: list[str], value: Any) -> None:
    """Set ``data[path[0]][path[1]]... = value``, creating mappings and indexing lists by number."""
    node: Any = data
    for depth, part in enumerate(path[:-1]):
        nxt = _child(node, part, path[: depth + 1], create=True)
        node = nxt
    last = path[-1]
    if isinstance(node, list):
        index = _index(node, last, path)
        node[index] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        raise UserError(f"cannot set {'.'.join(path)}: {'.'.join(path[:-1])} is not a mapping", source="--set")


def _index(node: list, part: str, path: list[str]) -> int:
    try:
        index = int(part)
    except ValueError:
        raise UserError(f"{'.'.join(path)}: {part!r} is not a list index", source="--set") from None
    if not -len(node) <= index < len(node):
        raise UserError(f"{'.'.join(path)}: index {index} is out of range (length {len(node)})", source="--set")
    return index


def _child(node: Any, part: str, path: list[str], create: bool) -> Any:
    if isinstance(node, list):
        return node[_index(node, part, path)]
    if not isinstance(node, dict):
        raise UserError(f"cannot set {'.'.join(path)}: parent is not a mapping", source="--set")
    if part not in node or node[part] is None:
        node[part] = {}
    return node[part]


def deep_merge(base: dict, top: dict) -> dict:
    """A copy of ``base`` with ``top`` merged in: mappings merge recursively, everything else is replaced."""
    out = copy.deepcopy(base)
    for key, value in top.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def read_yaml(path: Path) -> dict:
    """Read a YAML mapping from ``path``, resolving its ``include:`` list (paths relative to the file)."""
    path = Path(path)
    if not path.is_file():
        raise UserError("file not found" if not path.exists() else "not a file", source=str(path))
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise UserError(f"invalid YAML: {where}{problem}", source=str(path)) from None
    except UnicodeDecodeError:
        raise UserError("not a text file", source=str(path)) from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise UserError(f"expected a mapping at the top level, got {type(data).__name__}", source=str(path))
    includes = data.pop("include", []) or []
    if isinstance(includes, str):
        includes = [includes]
    if not isinstance(includes, list):
        raise UserError("'include' must be a path or a list of paths", source=str(path), field="include")
    merged: dict = {}
    for inc in includes:
        merged = deep_merge(merged, read_yaml(path.parent / str(inc)))
    return deep_merge(merged, data)


def format_validation_error(exc: ValidationError) -> str:
    """The most specific error of a pydantic ValidationError as 'field.path: what was expected'.

    For a union (a controller id or an inline spec) pydantic reports every branch; the deepest
    location is the branch the user meant.
    """
    errors = exc.errors()
    err = max(errors, key=lambda e: len(e["loc"]))
    loc = ".".join(str(p) for p in err["loc"] if not _is_union_tag(p))
    msg = err["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, ") :]
    if err["type"] == "extra_forbidden":
        msg = "unknown key"
    more = len(errors) - 1
    suffix = f" (and {more} more error{'s' if more > 1 else ''})" if more else ""
    return f"{loc}: {msg}{suffix}" if loc else f"{msg}{suffix}"


def _is_union_tag(part: Any) -> bool:
    # pydantic puts the chosen union member ('grid', 'str', 'ControllerSpec', ...) into error locations.
    return isinstance(part, str) and (part in {"grid", "random", "explicit", "str"} or part[:1].isupper() or "[" in part)


def scenario_from_dict(data: dict, source: str = "<scenario>") -> Scenario:
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        raise UserError(format_validation_error(exc), source=source) from None


def load_scenario(
    path: str | Path | None = None,
    overrides: Iterable[str] = (),
    seed: int | None = None,
) -> Scenario:
    """Load and validate a scenario file; ``overrides`` are ``a.b.c=value`` strings applied first.

    With ``path=None`` the defaults are used (8 robots, aggregation A1, 120 s).
    """
    data = read_yaml(Path(path)) if path is not None else {}
    for text in overrides:
        keys, value = parse_override(text)
        apply_override(data, keys, value)
    if seed is not None:
        data["seed"] = seed
    return scenario_from_dict(data, source=str(path) if path is not None else "<defaults>")


def dump_scenario(scenario: Scenario) -> str:
    """The fully resolved scenario as YAML (every default written out)."""
    return yaml.safe_dump(scenario.model_dump(mode="json"), sort_keys=False)
