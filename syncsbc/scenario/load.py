"""Reading scenario files: YAML, includes, ``--set`` overrides, and one-line validation errors."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any, Iterable

import yaml
from pydantic import ValidationError

from ..errors import UserError
from . import yamlio
from .model import Scenario
from .plugins import canonical_reference


def parse_override(text: str) -> tuple[list[str], Any]:
    """Split ``a.b.c=value`` into (["a", "b", "c"], value); the value is read as YAML (so 3, 0.5, true, [1, 2])."""
    if "=" not in text:
        raise UserError(f"override {text!r} must look like key.path=value", source="--set")
    key, raw = text.split("=", 1)
    path = [part for part in key.strip().split(".") if part]
    if not path:
        raise UserError(f"override {text!r} has an empty key", source="--set")
    if len(path) > yamlio.MAX_DEPTH or any(len(part) > 200 for part in path):
        raise UserError(f"override key {key.strip()[:80]!r} is too long", source="--set")
    try:
        value = yamlio.load_text(raw, f"--set {key.strip()}") if raw.strip() else ""
    except UserError as exc:
        raise UserError(str(exc).removeprefix(f"--set {key.strip()}: "), source="--set", field=key.strip()) from None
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


#: Deepest chain of ``include:`` files (a file that includes one that includes ... ).
MAX_INCLUDE_DEPTH = 16
#: Most files one scenario may read through includes, itself included.
MAX_INCLUDE_FILES = 256


def read_yaml(path: Path, _chain: tuple[Path, ...] = (), _count: list[int] | None = None) -> dict:
    """Read a YAML mapping from ``path``, resolving its ``include:`` list (paths relative to the file).

    Includes may nest :data:`MAX_INCLUDE_DEPTH` deep and read :data:`MAX_INCLUDE_FILES` files in all; a file
    that includes itself, directly or through others, is an error naming the cycle.
    """
    path = Path(path)
    count = [0] if _count is None else _count
    count[0] += 1
    if count[0] > MAX_INCLUDE_FILES:
        raise UserError(f"includes read more than {MAX_INCLUDE_FILES} files", source=str(path), field="include")
    data = yamlio.read_file(path)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise UserError(f"expected a mapping at the top level, got {type(data).__name__}", source=str(path))
    includes = data.pop("include", []) or []
    if isinstance(includes, str):
        includes = [includes]
    if not isinstance(includes, list) or not all(isinstance(inc, str) and inc for inc in includes):
        raise UserError("'include' must be a path or a list of paths", source=str(path), field="include")
    chain = _chain + (path.resolve(),)
    merged: dict = {}
    for inc in includes:
        target = path.parent / inc
        if target.resolve() in chain:
            names = " -> ".join(p.name for p in chain[chain.index(target.resolve()):]) + f" -> {target.name}"
            raise UserError(f"include cycle: {names}", source=str(path), field="include")
        if len(chain) >= MAX_INCLUDE_DEPTH:
            raise UserError(f"includes nest deeper than {MAX_INCLUDE_DEPTH} files", source=str(path), field="include")
        merged = deep_merge(merged, read_yaml(target, chain, count))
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


def scenario_from_dict(data: dict, source: str = "<scenario>", search_dirs: Iterable[str | Path] = ()) -> Scenario:
    """Validate ``data``; a ``module:Class`` protocol is also looked for in ``search_dirs`` (the file's folder).

    A ``protocol.stack`` naming an installed entry point (group ``syncsbc.protocols``) becomes its ``module:Class``.
    """
    protocol = data.get("protocol") if isinstance(data, dict) else None
    if isinstance(protocol, dict) and isinstance(protocol.get("stack"), str):
        reference = canonical_reference(protocol["stack"])
        if ":" in reference and ":" not in protocol["stack"]:
            data = {**data, "protocol": {**protocol, "stack": reference}}
    try:
        return Scenario.model_validate(data, context={"search_dirs": tuple(search_dirs)})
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
    if path is None:
        return scenario_from_dict(data, source="<defaults>")
    return scenario_from_dict(data, source=str(path), search_dirs=(Path(path).parent,))


def dump_scenario(scenario: Scenario) -> str:
    """The fully resolved scenario as YAML (every default written out)."""
    return yaml.safe_dump(scenario.model_dump(mode="json"), sort_keys=False)
