"""Each sender's receivers at the current positions, found cheaply enough to do at every broadcast.

Two caches make this cheap (a Verlet list, as in molecular dynamics):

- Candidate lists: for each sender, the robots within its reach plus a skin, computed from reference
  positions. While no robot has moved more than half the skin since then, every robot within reach
  now is on that list, so only the list needs checking; when one may have (a coordinate moved more
  than half the skin over sqrt 2), the lists are rebuilt.
- Positions: the kernel's array is read at every call, and the work above is redone only when its
  bytes differ from the last call's (positions change once per physics tick; not at all in a static
  scene).

The exact test on the short list, ``dx*dx + dy*dy <= reach**2`` on Python floats, is the same IEEE
arithmetic as ``graph.squared_distances``, so the verdict at the boundary is the same. Built with
``distances=False`` (the medium, when its loss does not depend on distance), the cache gives receivers
alone, and the skin check and the test on the short list run compiled on the position array
(``neighbours_compiled``, the same arithmetic), so a physics tick costs no conversion of every position
to Python floats.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from .graph import radius_pairs

#: Default skin, metres: with robots at 0.2 m/s (the HeRo limit), lists last at least 0.5 s.
SKIN_M = 0.2


class Neighbourhoods:
    """``of(sender)``: robots within ``sqrt(reach2_m2[sender])`` of the sender (sender excluded), ascending,
    with their squared distances (square metres; None when built with ``distances=False``, which is
    quicker), at the positions of the last ``refresh``."""

    def __init__(
        self, positions: Callable[[], np.ndarray], reach2_m2: Sequence[float], skin_m: float = SKIN_M,
        distances: bool = True,
    ):
        self._positions = positions
        self._distances = bool(distances)
        if not self._distances:
            from . import neighbours_compiled  # numba, imported only by the caches that use it

            self._compiled = neighbours_compiled
            self._receivers = neighbours_compiled.receivers
        self._reach2 = list(reach2_m2)
        self._outer_m = max((r**0.5 for r in self._reach2), default=0.0) + skin_m
        self._half_skin_axis = skin_m / 2 / 2**0.5
        self._key: bytes | None = None
        self._ref: np.ndarray | None = None  # positions the candidate lists were computed from
        self._cand: list[list[int]] = []
        self._lists = np.zeros(1, dtype=np.int64)  # the candidate lists as compiled.receivers reads them
        self._out_at = 0  # where it writes the receivers in them
        self._xs: list[float] | None = []  # positions as Python floats (None: not derived since the last change)
        self._ys: list[float] = []
        self._found: dict[int, tuple[tuple[int, ...], list[float]]] = {}
        self.pos: np.ndarray = np.empty((0, 2))  #: the positions of the last refresh, metres
        self.seen: np.ndarray | None = None  #: the last array read (a caller's key; see ``Medium``'s snapshots)

    def refresh(self) -> np.ndarray:
        """Read the current positions (redoing cached work if they changed) and return them."""
        pos = self._positions()
        key = pos.tobytes()
        if key != self._key:
            self._changed(pos, key)
        return pos

    def _changed(self, pos: np.ndarray, key: bytes) -> None:
        self._key = key
        if pos.dtype != np.float64:
            pos = pos.astype(np.float64)  # the tests run in float64, as on Python floats
        self.pos = pos
        self._found.clear()
        ref = self._ref
        if not self._distances:
            self._xs = None
            if ref is None or ref.shape != pos.shape or self._compiled.moved_beyond(pos, ref, self._half_skin_axis):
                self._rebase(pos)
            return
        flat = pos.ravel().tolist()
        self._xs, self._ys = flat[0::2], flat[1::2]
        if ref is None or ref.shape != pos.shape:
            self._rebase(pos)
            return
        # No coordinate moved more than half the skin over sqrt(2): no robot moved more than half the skin.
        buf = self._buf
        np.subtract(pos, ref, out=buf)
        np.abs(buf, out=buf)
        if float(buf.max()) > self._half_skin_axis:
            self._rebase(pos)

    def _rebase(self, pos: np.ndarray) -> None:
        """Candidate lists of every robot at ``pos``: one compiled cell-list pass (distances=False) or
        one KD-tree query."""
        self._ref = np.array(pos, dtype=float, copy=True)
        self._buf = np.empty_like(self._ref)
        n = len(pos)
        if not self._distances:
            self._lists = self._compiled.lists_within(self._ref, self._outer_m)
            self._out_at = self._compiled.output_offset(self._lists, n)
            return
        pairs, _ = radius_pairs(self._ref, self._outer_m)
        src = np.concatenate([pairs[:, 0], pairs[:, 1]])
        dst = np.concatenate([pairs[:, 1], pairs[:, 0]])
        order = np.lexsort((dst, src))
        src, dst = src[order], dst[order]
        # One list of every candidate, cut per sender in Python (np.split and a tolist per robot cost
        # several times more at 1000 robots).
        bounds = [0, *np.searchsorted(src, np.arange(1, n)).tolist(), len(dst)]
        flat = dst.tolist()
        self._cand = [flat[a:b] for a, b in zip(bounds, bounds[1:])]

    def now(self, sender: int) -> tuple[tuple[int, ...], list[float]]:
        """``refresh()`` then ``of(sender)``: the receivers of ``sender`` at the current positions."""
        pos = self._positions()
        key = pos.tobytes()
        if key != self._key:
            self._changed(pos, key)
        found = self._found.get(sender)
        return found if found is not None else self.of(sender)

    def of(self, sender: int) -> tuple[tuple[int, ...], list[float]]:
        """Receivers of ``sender`` (ascending) and their squared distances."""
        found = self._found.get(sender)
        if found is not None:
            return found
        if not self._distances:
            at = self._out_at
            k = self._receivers(self.pos, self._lists, sender, self._reach2[sender])
            found = self._found[sender] = (tuple(self._lists[at : at + k].tolist()), None)  # type: ignore[assignment]
            return found
        cand = self._cand[sender]
        xs, ys = self._xs, self._ys
        x, y, reach2 = xs[sender], ys[sender], self._reach2[sender]
        recv: list[int] = []
        dist2: list[float] = []
        for j in cand:
            dx = xs[j] - x
            dy = ys[j] - y
            q = dx * dx + dy * dy
            if q <= reach2:
                recv.append(j)
                dist2.append(q)
        found = self._found[sender] = (tuple(recv), dist2)
        return found

    def d2(self, a: int, b: int) -> float:
        """Squared distance between robots ``a`` and ``b`` at the positions of the last refresh, square metres."""
        if self._xs is None:
            flat = self.pos.ravel().tolist()
            self._xs, self._ys = flat[0::2], flat[1::2]
        dx = self._xs[b] - self._xs[a]
        dy = self._ys[b] - self._ys[a]
        return dx * dx + dy * dy
