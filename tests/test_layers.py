"""The layer plan of docs/architecture.md, enforced on every import of the project's own modules.

Every module of syncsbc/ and protocols/ (installed as ``syncsbc.protocols``) is parsed with ast; every
``import`` and ``from ... import`` counts, at module level, inside functions and under ``TYPE_CHECKING``
alike, relative ones resolved. A module may import its own package and the layers below it; two packages
on one layer may not import each other (except where ``SAME_LAYER`` allows it); and no chain of imports
between modules may lead back to where it started. Imports by computed name (``importlib``) are not seen.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

import networkx as nx

ROOT = Path(__file__).resolve().parents[1]

#: Layer of each top-level part of the package (``syncsbc.<part>``); docs/architecture.md draws the same.
LAYERS: dict[str, int] = {
    "core": 0, "errors": 0, "protocols": 0,  # ground floor: nothing of the project
    "scenario": 1,
    "measure": 2,
    "sim": 3, "net": 3, "learn": 3, "host": 3,
    "pipeline": 4,
    "report": 5, "testing": 5, "live": 5,
    "experiments": 6,
    "commands": 7, "cli": 7, "__init__": 7, "__main__": 7,  # the entry points: anything
}
#: Same-layer imports that are allowed, as (importer part, imported part).
SAME_LAYER: set[tuple[str, str]] = {
    (a, b) for a in ("commands", "cli", "__init__", "__main__") for b in ("commands", "cli", "__init__", "__main__")
} | {("live", "testing")}  # live mode checks its robots' events with the conformance kit's checkers


@dataclass(frozen=True)
class Edge:
    source: str  # importing module
    target: str  # imported module (or package)
    path: Path
    line: int

    def __str__(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line} ({self.source}) -> {self.target}"


def _modules() -> dict[str, Path]:
    """Module name -> file, for syncsbc/ and protocols/ (as syncsbc.protocols)."""
    found: dict[str, Path] = {}
    for base, prefix in ((ROOT / "syncsbc", ("syncsbc",)), (ROOT / "protocols", ("syncsbc", "protocols"))):
        for path in sorted(base.rglob("*.py")):
            rel = path.relative_to(base)
            if base.name == "syncsbc" and rel.parts[0] == "protocols":
                continue  # a link to protocols/ in some checkouts; read from protocols/ itself
            parts = (*prefix, *rel.parts[:-1]) + (() if path.name == "__init__.py" else (path.stem,))
            found[".".join(parts)] = path
    return found


MODULES = _modules()


def _edges(module: str, path: Path, source: str) -> list[Edge]:
    """The project imports in ``source``, the text of ``module`` (file ``path``)."""
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    edges = []
    for node in ast.walk(ast.parse(source, filename=str(path))):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                where = ".".join(base + ([node.module] if node.module else []))
            else:
                where = node.module or ""
            # ``from pkg import name``: the submodule pkg.name when there is one, else pkg itself
            names = [f"{where}.{a.name}" if f"{where}.{a.name}" in MODULES else where for a in node.names]
        else:
            continue
        for name in dict.fromkeys(names):
            if name == "syncsbc" or name.startswith("syncsbc."):
                edges.append(Edge(module, name, path, node.lineno))
    return edges


EDGES = [e for m, p in MODULES.items() for e in _edges(m, p, p.read_text(encoding="utf-8"))]


def _part(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1:
        return "__init__"
    return parts[1]


def _offence(edge: Edge) -> str | None:
    a, b = _part(edge.source), _part(edge.target)
    if a == b:
        return None
    if a not in LAYERS:
        return f"{a} is in no layer (add syncsbc.{a} to LAYERS and docs/architecture.md)"
    if b not in LAYERS:
        return f"{b} is in no layer (add syncsbc.{b} to LAYERS and docs/architecture.md)"
    if LAYERS[a] == 0:
        return f"{a} is on the ground floor and imports nothing of the project"
    if LAYERS[b] > LAYERS[a]:
        return f"up from L{LAYERS[a]} {a} to L{LAYERS[b]} {b}"
    if LAYERS[b] == LAYERS[a] and (a, b) not in SAME_LAYER:
        return f"across L{LAYERS[a]}, {a} to {b}"
    return None


def _resolved(edge: Edge) -> bool:
    return edge.target in MODULES


def test_every_import_resolves():
    missing = [str(e) for e in EDGES if not _resolved(e)]
    assert not missing, "imports of modules that do not exist:\n" + "\n".join(missing)


def test_no_import_goes_up_or_across():
    bad = [f"{e}: {why}" for e in EDGES if (why := _offence(e))]
    assert not bad, f"{len(bad)} import(s) against the layer plan:\n" + "\n".join(bad)


def test_no_import_cycles():
    graph = nx.DiGraph()
    where: dict[tuple[str, str], Edge] = {}
    for e in EDGES:
        if _resolved(e) and e.source != e.target:
            graph.add_edge(e.source, e.target)
            where.setdefault((e.source, e.target), e)
    cycles = [c for c in nx.strongly_connected_components(graph) if len(c) > 1]
    lines = []
    for comp in cycles:
        cycle = nx.find_cycle(graph.subgraph(comp))
        lines.append(" ; ".join(str(where[(a, b)]) for a, b in cycle))
    assert not lines, f"{len(lines)} import cycle(s):\n" + "\n".join(lines)


def test_the_checker_sees_every_kind_of_import():
    """Relative, absolute, function-level and TYPE_CHECKING imports are all edges, resolved to modules."""
    assert "syncsbc.protocols.base" in MODULES and "syncsbc.core.rng" in MODULES
    assert {_part(m) for m in MODULES} <= set(LAYERS), sorted({_part(m) for m in MODULES} - set(LAYERS))
    source = (
        "from typing import TYPE_CHECKING\n"
        "from ..core import rng\n"
        "from .world import World\n"
        "if TYPE_CHECKING:\n    from ..report.rundir import RunDir\n"
        "def f():\n    from .. import errors\n    import syncsbc.net.medium\n    from ..protocols.base import Message\n"
    )
    edges = _edges("syncsbc.sim.probe", ROOT / "syncsbc" / "sim" / "probe.py", source)
    by_target = {e.target: e for e in edges}
    assert set(by_target) == {"syncsbc.core.rng", "syncsbc.sim.world", "syncsbc.report.rundir", "syncsbc.errors",
                              "syncsbc.net.medium", "syncsbc.protocols.base"}
    assert by_target["syncsbc.report.rundir"].line == 5 and by_target["syncsbc.errors"].line == 7
    assert "up from L3 sim to L5 report" in _offence(by_target["syncsbc.report.rundir"])
    assert "across L3, sim to net" in _offence(by_target["syncsbc.net.medium"])
    assert not any(_offence(by_target[t]) for t in ("syncsbc.core.rng", "syncsbc.sim.world", "syncsbc.errors",
                                                     "syncsbc.protocols.base"))
    inside = _edges("syncsbc.protocols.belief", ROOT / "protocols" / "belief" / "__init__.py", "from ..base import Message\n")
    assert [e.target for e in inside] == ["syncsbc.protocols.base"]
    assert "ground floor" in _offence(Edge("syncsbc.core.rng", "syncsbc.errors", ROOT, 1))
