"""Communication graphs for the in-memory harness: static, or scripted (a static graph per time span).

Undirected; robots are 0..n-1. ``neighbours(i, t)`` is who hears a broadcast robot i makes at time t.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Iterable, Sequence

Edge = tuple[int, int]


def _adjacency(n: int, edges: Iterable[Edge]) -> tuple[frozenset[int], ...]:
    adj: list[set[int]] = [set() for _ in range(n)]
    for a, b in edges:
        if not (0 <= a < n and 0 <= b < n) or a == b:
            raise ValueError(f"bad edge {(a, b)} for {n} robots")
        adj[a].add(b)
        adj[b].add(a)
    return tuple(frozenset(s) for s in adj)


@dataclass(frozen=True)
class StaticGraph:
    """A fixed undirected graph on ``n`` robots."""

    n: int
    edges: tuple[Edge, ...]
    _adj: tuple[frozenset[int], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        edges = tuple(sorted({(min(a, b), max(a, b)) for a, b in self.edges}))
        object.__setattr__(self, "edges", edges)
        object.__setattr__(self, "_adj", _adjacency(self.n, edges))

    def neighbours(self, i: int, t: float = 0.0) -> frozenset[int]:
        return self._adj[i]

    def is_connected(self) -> bool:
        return self.n <= 1 or len(_reach(self._adj, 0)) == self.n

    def diameter(self) -> int:
        """Longest shortest path in hops; raises ValueError when disconnected."""
        if not self.is_connected():
            raise ValueError("graph is not connected")
        return max((max(_reach(self._adj, s).values()) for s in range(self.n)), default=0)


@dataclass(frozen=True)
class ScriptedGraph:
    """Static graphs that take over at given times: ``spans = [(t0, graph0), (t1, graph1), ...]`` with t0 <= 0."""

    spans: tuple[tuple[float, StaticGraph], ...]

    def __post_init__(self) -> None:
        spans = tuple(sorted(self.spans, key=lambda s: s[0]))
        if not spans or spans[0][0] > 0:
            raise ValueError("the first span must start at or before t = 0")
        if len({g.n for _, g in spans}) != 1:
            raise ValueError("every span must have the same number of robots")
        object.__setattr__(self, "spans", spans)

    @property
    def n(self) -> int:
        return self.spans[0][1].n

    def at(self, t: float) -> StaticGraph:
        current = self.spans[0][1]
        for start, graph in self.spans:
            if start <= t:
                current = graph
        return current

    def neighbours(self, i: int, t: float = 0.0) -> frozenset[int]:
        return self.at(t).neighbours(i, t)


def _reach(adj: Sequence[frozenset[int]], source: int) -> dict[int, int]:
    dist = {source: 0}
    queue = deque([source])
    while queue:
        u = queue.popleft()
        for v in adj[u]:
            if v not in dist:
                dist[v] = dist[u] + 1
                queue.append(v)
    return dist


def line(n: int) -> StaticGraph:
    return StaticGraph(n, tuple((i, i + 1) for i in range(n - 1)))


def ring(n: int) -> StaticGraph:
    return StaticGraph(n, tuple((i, (i + 1) % n) for i in range(n)) if n > 2 else line(n).edges)


def complete(n: int) -> StaticGraph:
    return StaticGraph(n, tuple((i, j) for i in range(n) for j in range(i + 1, n)))


def star(n: int) -> StaticGraph:
    return StaticGraph(n, tuple((0, i) for i in range(1, n)))


def empty(n: int) -> StaticGraph:
    return StaticGraph(n, ())
