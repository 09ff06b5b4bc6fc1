"""Reading untrusted YAML: one bounded loader for scenario, sweep and tune files and run directories.

Before anything is built the loader checks the file size, the nesting depth, the number of nodes the
document expands to (aliases counted every time they are used, so an alias bomb is refused while it is
still a few kilobytes) and duplicate keys. Only plain data comes back: mappings, lists, strings, numbers,
booleans and null (``!!binary`` and ``!!set`` are refused; a date stays the string it was written as).
Every problem is a one-line :class:`~syncsbc.errors.UserError` naming the file, the line and the key.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml
from yaml.composer import Composer
from yaml.constructor import SafeConstructor
from yaml.nodes import MappingNode, Node, ScalarNode
from yaml.parser import Parser
from yaml.reader import Reader
from yaml.resolver import Resolver
from yaml.scanner import Scanner

from ..errors import UserError

#: Largest YAML file read, bytes.
MAX_FILE_BYTES = 4 * 1024 * 1024
#: Deepest nesting of mappings and lists.
MAX_DEPTH = 64
#: Most nodes a document may expand to (every use of an alias counts its whole subtree again).
MAX_NODES = 1_000_000
#: Longest scalar (a string or a number written out), characters.
MAX_SCALAR_CHARS = 1_000_000


class _Refused(yaml.YAMLError):
    """A bound or rule of this loader, raised at the node that breaks it."""

    def __init__(self, problem: str, node: Node | None):
        super().__init__(problem)
        self.problem = problem
        self.problem_mark = node.start_mark if node is not None else None


class _Constructor(SafeConstructor):
    """SafeConstructor that refuses duplicate keys."""

    def construct_mapping(self, node, deep=False):  # type: ignore[override]
        if isinstance(node, MappingNode):
            seen: dict[Any, Node] = {}
            for key_node, _ in node.value:  # the node's own keys (a '<<' merge may be overridden)
                if isinstance(key_node, ScalarNode) and key_node.tag != "tag:yaml.org,2002:merge":
                    key = self.construct_scalar(key_node)
                    if key in seen and key_node.tag == seen[key].tag:
                        raise _Refused(f"duplicate key {key!r} (first on line {seen[key].start_mark.line + 1})", key_node)
                    seen[key] = key_node
        return super().construct_mapping(node, deep=deep)


class _DepthComposer(Composer):
    """The pure-Python composer with a depth bound, so composing never recurses deeply."""

    _depth = 0

    def compose_node(self, parent, index):  # type: ignore[override]
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise _Refused(f"nested deeper than {MAX_DEPTH} levels", parent)
            return Composer.compose_node(self, parent, index)
        finally:
            self._depth -= 1


class _Resolver(Resolver):
    """YAML 1.2 booleans: only true/false (any of three cases) are booleans; on/off/yes/no stay text.

    YAML 1.1 reads a bare ``on`` as True, so ``belief: {on: 0.5}`` would name a key True."""


_Resolver.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag != "tag:yaml.org,2002:bool"]
    for first, resolvers in Resolver.yaml_implicit_resolvers.items()
}
_Resolver.add_implicit_resolver(
    "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF")
)


try:  # libyaml parses and composes in C (about ten times faster) and bounds nesting itself
    from yaml._yaml import CParser

    class BoundedLoader(CParser, _Constructor, _Resolver):  # type: ignore[misc]
        def __init__(self, stream):
            CParser.__init__(self, stream)
            _Constructor.__init__(self)
            _Resolver.__init__(self)

except ImportError:  # pragma: no cover - PyYAML without libyaml

    class BoundedLoader(Reader, Scanner, Parser, _DepthComposer, _Constructor, _Resolver):  # type: ignore[no-redef]
        def __init__(self, stream):
            Reader.__init__(self, stream)
            Scanner.__init__(self)
            Parser.__init__(self)
            _DepthComposer.__init__(self)
            _Constructor.__init__(self)
            _Resolver.__init__(self)


def _refuse(loader: yaml.SafeLoader, node: Node) -> Any:
    raise _Refused(f"the YAML tag {node.tag.replace('tag:yaml.org,2002:', '!!')} is not supported", node)


def _timestamp_as_text(loader: yaml.SafeLoader, node: Node) -> str:
    return loader.construct_scalar(node)


_Constructor.add_constructor("tag:yaml.org,2002:binary", _refuse)
_Constructor.add_constructor("tag:yaml.org,2002:set", _refuse)
_Constructor.add_constructor("tag:yaml.org,2002:timestamp", _timestamp_as_text)


def _check_size(root: Node) -> None:
    """Count the nodes ``root`` expands to (aliases share nodes, so memoise per node), refusing past MAX_NODES."""
    sizes: dict[int, int] = {}
    heights: dict[int, int] = {}
    # iterative post-order walk: a node's size is 1 + its children's (a shared child counts each time)
    stack: list[tuple[Node, bool]] = [(root, False)]
    on_path: set[int] = set()
    while stack:
        node, expanded = stack.pop()
        key = id(node)
        if key in sizes:
            continue
        if isinstance(node, ScalarNode):
            if len(node.value) > MAX_SCALAR_CHARS:
                raise _Refused(f"a value longer than {MAX_SCALAR_CHARS} characters", node)
            sizes[key] = 1
            continue
        children = [c for pair in node.value for c in pair] if isinstance(node, MappingNode) else list(node.value)
        if not expanded:
            if key in on_path:
                raise _Refused("a recursive alias (a node that contains itself)", node)
            on_path.add(key)
            stack.append((node, True))
            for child in children:
                if id(child) not in sizes:
                    if id(child) in on_path:
                        raise _Refused("a recursive alias (a node that contains itself)", child)
                    stack.append((child, False))
            continue
        on_path.discard(key)
        total = 1 + sum(sizes[id(c)] for c in children)
        if total > MAX_NODES:
            raise _Refused(f"the document expands to more than {MAX_NODES} values (aliases count each use)", node)
        sizes[key] = total
        height = 1 + max((heights.get(id(c), 1) for c in children), default=0)
        if height > MAX_DEPTH:
            raise _Refused(f"nested deeper than {MAX_DEPTH} levels", node)
        heights[key] = height


def _check_depth(root: Node) -> None:
    """Refuse a tree (no aliases) deeper than MAX_DEPTH, walking it without recursion."""
    stack = [(root, 1)]
    while stack:
        node, depth = stack.pop()
        if isinstance(node, ScalarNode):
            if len(node.value) > MAX_SCALAR_CHARS:
                raise _Refused(f"a value longer than {MAX_SCALAR_CHARS} characters", node)
            continue
        if depth > MAX_DEPTH:
            raise _Refused(f"nested deeper than {MAX_DEPTH} levels", node)
        if isinstance(node, MappingNode):
            stack.extend((child, depth + 1) for pair in node.value for child in pair if not isinstance(child, ScalarNode))
        else:
            stack.extend((child, depth + 1) for child in node.value if not isinstance(child, ScalarNode))


def _where(exc: yaml.YAMLError) -> str:
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    return f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""


def load_text(text: str, source: str) -> Any:
    """Parse one YAML document from ``text`` within the bounds above; ``source`` names it in errors."""
    if len(text) > MAX_FILE_BYTES:
        raise UserError(f"larger than {MAX_FILE_BYTES // (1024 * 1024)} MiB", source=source)
    loader = BoundedLoader(text)
    try:
        root = loader.get_single_node()
        if root is None:
            return None
        if "&" in text:  # anchors, so aliases may multiply the document: count what it expands to
            _check_size(root)
        else:  # every node appears once: only the depth needs checking
            _check_depth(root)
        return loader.construct_document(root)
    except _Refused as exc:
        raise UserError(f"invalid YAML: {_where(exc)}{exc.problem}", source=source) from None
    except yaml.YAMLError as exc:
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise UserError(f"invalid YAML: {_where(exc)}{' '.join(str(problem).split())}", source=source) from None
    except (ValueError, OverflowError, RecursionError, TypeError) as exc:  # e.g. an integer of 5000 digits
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise UserError(f"invalid YAML value: {first}", source=source) from None
    finally:
        loader.dispose()


def read_text(path: Path) -> str:
    """The UTF-8 text of ``path``; a missing, huge, binary or non-UTF-8 file is a one-line UserError."""
    path = Path(path)
    src = str(path)
    if not path.exists():
        raise UserError("file not found", source=src)
    if not path.is_file():
        raise UserError("not a file", source=src)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise UserError(f"larger than {MAX_FILE_BYTES // (1024 * 1024)} MiB ({size} bytes)", source=src)
        raw = path.read_bytes()
    except OSError as exc:
        raise UserError(f"cannot read: {exc.strerror or exc}", source=src) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise UserError(f"line {line}: not UTF-8 text (byte 0x{raw[exc.start]:02x}); save the file as UTF-8", source=src) from None
    if "\x00" in text:
        raise UserError("not a text file (it holds NUL bytes)", source=src)
    return text.removeprefix("\ufeff")


def read_file(path: Path) -> Any:
    """Read and parse the YAML file ``path`` (see :func:`read_text` and :func:`load_text`)."""
    return load_text(read_text(path), str(path))
