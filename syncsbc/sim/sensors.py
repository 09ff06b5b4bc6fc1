"""The forward time-of-flight sensor: a cone of rays from the robot's front edge, with noise.

Geometry. Robot i's sensor sits on its body edge at ``p_i + radius * h_i`` (``h_i`` the unit heading).
``rays`` rays leave it at angles evenly spread over ``fov_deg`` around the heading (``rays = 1``: one
ray along the heading), each ``range_m`` long. A ray stops at the first robot body (a circle) or at an
arena wall (the inner faces x = 0, x = width_m, y = 0, y = height_m). The true distance is the nearest
stop over all rays, measured from the sensor, or ``range_m`` when nothing lies within range. Because
every ray leaves the body outwards (the half-cone is below 90 degrees), a robot never sees itself; a
sensor that starts inside another body (a fresh contact overlaps for a tick or two) reads 0, and so do
rays that start beyond a wall face and point outwards.

Reading. ``d + noise_frac * d * z`` with z standard normal, clipped to [0, range_m], rounded to
``quantum_m``; with probability ``dropout_p`` the sample is lost and reads ``range_m``. A reading with
nothing in range is exactly ``range_m``. Robot i's z and dropout draws come from its own Generator,
buffered in blocks, so adding robots or reading robots in another order never changes robot i's noise.

Backends. ``"compiled"`` (the default) runs the numpy backend's arithmetic compiled with numba
(:mod:`syncsbc.sim.tof_compiled`), one call per batch of reads, testing only the robots near each
sensor's cone; it returns the numpy backend's distances bit for bit. ``"numpy"`` (the fastest of the
other two at 8, 100 and 1000 robots, see docs/world.md) intersects every ray analytically with the circles and the four wall lines, by one of three paths
that compute the same numbers and differ only in what they skip: up to ``DENSE_MAX_PAIRS`` (robot,
sensor) pairs, every ray against every robot; below ``KDTREE_MIN_ROBOTS`` robots, a cone test on every
pair, then rays on the cone's robots up to a bound set by the nearest one; from then on, one scipy
cKDTree per call (each sensor's ``KNN`` nearest robots first, settled when the answer is no farther
than the k-th one's surface, as in a pile; the rest cone-test the robots in a disc around the cone).
``"pymunk"`` runs one ``Space.segment_query_first`` per ray; it is the reference the numpy backend is
tested against. The two differ only where a sensor starts inside another body (pymunk ignores that
body; numpy reads 0).
"""

from __future__ import annotations

import math
from typing import Literal, Sequence

import numpy as np
import pymunk
from scipy.spatial import cKDTree

from ..scenario.world import SensorConfig
from . import tof_compiled
from .world import World

#: Up to this many (robot, sensor) pairs in one call, every ray is tested against every robot at once.
DENSE_MAX_PAIRS = 2048
#: Swarms at least this large prune candidate robots with a cKDTree; smaller ones cone-test every pair.
KDTREE_MIN_ROBOTS = 128
#: Nearest robots tested per sensor in the first pruning stage.
KNN = 6
#: Swarms this small compute every robot's distance on a tick's first read (for that tick's later reads).
_ALL_AT_ONCE = 16
#: Noise draws buffered per robot (a speed knob; it does not change the numbers drawn).
_NOISE_BLOCK = 256
_NONE = np.array(-1, dtype=np.intp)  # "no robot seen", and 0 m: 0-d arrays, which numpy takes faster
_ZERO = np.array(0.0)  # than Python numbers


class TofSensor:
    """Time-of-flight sensors of every robot in ``world``; ``noise_rngs`` holds one Generator per robot."""

    def __init__(
        self,
        config: SensorConfig,
        world: World,
        noise_rngs: Sequence[np.random.Generator],
        *,
        backend: Literal["compiled", "numpy", "pymunk"] = "compiled",
    ):
        if len(noise_rngs) != world.n:
            raise ValueError(f"need one noise Generator per robot ({world.n}), got {len(noise_rngs)}")
        if backend not in ("compiled", "numpy", "pymunk"):
            raise ValueError(f"unknown sensor backend {backend!r}; expected 'compiled', 'numpy' or 'pymunk'")
        self.config = config
        self.world = world
        self.backend = backend
        self.range_m = float(config.range_m)
        half = math.radians(config.fov_deg) / 2
        offsets = np.linspace(-half, half, config.rays) if config.rays > 1 else np.zeros(1)
        self.ray_offsets_rad = offsets
        co, so = np.cos(offsets), np.sin(offsets)
        # _rot (2 * rays, 2) @ head.T (2, m): every ray's x components (first rays rows), then its y
        # components; ray k is the heading rotated by offsets[k].
        self._rot = np.block([[co[:, None], -so[:, None]], [so[:, None], co[:, None]]])
        self._nrays = config.rays
        self._tan_half, self._cos_half = math.tan(half), math.cos(half)
        # Smallest disc (centre at distance `_ball_ahead` along the heading) that contains the cone.
        r = world.radius_m
        L = self.range_m
        enc_mid = L * math.sqrt(max(0.25, 1.25 - math.cos(half)))
        self._ball_ahead, self._ball_r = (L / 2, enc_mid + r) if enc_mid < L else (0.0, L + r)
        self._size = np.array([world.width_m, world.height_m])[:, None, None]  # (2, 1, 1) arena, metres
        self._rngs = list(noise_rngs)
        self._frac, self._dropout, self._quantum = config.noise_frac, config.dropout_p, config.quantum_m
        self._noisy = config.noise_frac > 0 or config.dropout_p > 0
        n = world.n
        # Robot i's noise block is rows i * _NOISE_BLOCK on: per sample, the gain 1 + noise_frac * z
        # and the dropout uniform. _at[i] is its next row, _end[i] the row after its block.
        self._gain_u = np.zeros((n * _NOISE_BLOCK, 2))
        self._end = np.arange(1, n + 1) * _NOISE_BLOCK
        self._at = self._end.copy()  # all used up: filled on the first read
        self._safe = 0  # reads that cannot use up any robot's block (a lower bound)
        self._shape_index = {shape: i for i, shape in enumerate(world.shapes)}
        # True distances of the current tick (the world only changes when it steps).
        self._cache_step = -1
        self._cached = np.zeros(n, dtype=bool)
        self._dist = np.zeros(n)
        self._hit = np.zeros(n, dtype=np.intp)
        self._all = np.arange(n)  # the index of "every robot" (small swarms)
        # 0-d arrays: numpy takes them faster than Python floats.
        self._range, self._q = np.array(self.range_m), np.array(self._quantum)
        self._self_all = None  # _self_offsets(self._all), made on first use
        self._compiled = backend == "compiled"
        # The compiled backend: grid cells about a quarter of the cone's length (at least a body across).
        self._cell = max(self.range_m / 4, 2 * r) if n > tof_compiled.GRID_MIN_ROBOTS else 0.0
        self._geom = (
            config.rays, r, world.width_m, world.height_m, self.range_m, self._tan_half, self._cos_half,
            math.sin(half), self._cell,
        )

    # ------------------------------------------------------------------ public API
    def read(self, robots: np.ndarray, return_hit: bool = False) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """Noisy readings, metres, for the distinct robot indices ``robots`` (one sample each).

        With ``return_hit``, also the robot each reading saw: its index, or -1 for a wall, nothing in
        range, a lost sample or a reading that came out at ``range_m`` (for robot-only detection).
        """
        idx = np.asarray(robots, dtype=np.intp).reshape(-1)
        if idx.size == 0:
            return (np.zeros(0), np.zeros(0, dtype=np.intp)) if return_hit else np.zeros(0)
        if self._compiled:
            return self._read_compiled(idx, return_hit)
        d, hit = self._true(idx)  # fancy-indexed copies: safe to modify
        L = self._range
        if self._noisy:
            gain_u = self._draw(idx)
            noisy = d * gain_u[:, 0]
            noisy[d >= L] = L  # nothing in range stays exactly range_m
            d = np.maximum(noisy, _ZERO)
        if self._quantum > 0:
            d = np.rint(d / self._q) * self._q
        d = np.minimum(d, L)
        if self._dropout > 0:
            d[gain_u[:, 1] < self._dropout] = L
        if return_hit:
            return d, np.where(d < L, hit, _NONE)
        return d

    def true_distances(self, robots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(distance_m, hit_robot) for robot indices ``robots``, noiseless.

        ``distance_m`` is the nearest stop of any ray (``range_m`` if none); ``hit_robot`` is the index
        of the robot that stopped it, or -1 for a wall or nothing in range. Computed once per robot and
        world tick (keyed on ``World.steps``): several reads in one tick share the geometry.
        """
        idx = np.asarray(robots, dtype=np.intp).reshape(-1)
        if idx.size == 0:
            return np.zeros(0), np.zeros(0, dtype=np.intp)
        return self._true(idx)

    def _true(self, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """true_distances for a non-empty (m,) intp index array."""
        if self._compiled:
            self._geometry(idx)
            return self._dist[idx], self._hit[idx]
        compute = self._pymunk_distances if self.backend == "pymunk" else self._numpy_distances
        fresh = self.world.steps != self._cache_step  # the world moved: forget the last tick's distances
        self._cache_step = self.world.steps
        if self.world.n <= _ALL_AT_ONCE:  # as cheap as a few: everyone at once, for the tick's later calls
            if fresh:
                self._dist, self._hit = compute(self._all)
        else:
            if fresh:
                self._cached[:] = False
            need = idx[~self._cached[idx]]
            if need.size:
                self._dist[need], self._hit[need] = compute(need)
                self._cached[need] = True
        return self._dist[idx], self._hit[idx]

    # ------------------------------------------------------------------ compiled backend
    def _geometry(self, idx: np.ndarray) -> None:
        """Bring ``_dist`` / ``_hit`` of robots ``idx`` up to this tick (the same batches as ``_true``)."""
        world = self.world
        if world.steps != self._cache_step:  # the world moved: forget the last tick's distances
            self._cache_step = world.steps
            if world.n <= _ALL_AT_ONCE:
                self._compiled_distances(self._all)
                return
            self._cached[:] = False
        elif world.n <= _ALL_AT_ONCE:
            return
        need = idx[~self._cached[idx]]
        if need.size:
            self._compiled_distances(need)
            self._cached[need] = True

    def _compiled_distances(self, idx: np.ndarray) -> None:
        hvec = self.world.heading_vectors()
        head = hvec if idx is self._all else hvec[idx]
        # The rays as the numpy backend makes them (a BLAS product: its rounding is part of the numbers).
        u = self._rot @ head.T
        tof_compiled.true_distances(idx, self.world.positions(), hvec, u, *self._geom, self._dist, self._hit)

    def _read_compiled(self, idx: np.ndarray, return_hit: bool) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        self._geometry(idx)
        if self._noisy:
            if self._safe == 0:
                self._refill()
            self._safe -= 1
        d = np.empty(idx.size)
        hit = np.empty(idx.size, dtype=np.intp)
        tof_compiled.readings(
            idx, self._dist, self._hit, self._gain_u, self._at, self._noisy, self._dropout, self._quantum,
            self.range_m, d, hit,
        )
        return (d, hit) if return_hit else d

    def origins(self, robots: np.ndarray) -> np.ndarray:
        """(m, 2) sensor positions (front body edge), metres."""
        idx = np.asarray(robots, dtype=np.intp).reshape(-1)
        return self.world.positions()[idx] + self.world.radius_m * self.world.heading_vectors()[idx]

    # ------------------------------------------------------------------ noise
    def _draw(self, idx: np.ndarray) -> np.ndarray:
        """(m, 2) per robot read: the noise gain ``1 + noise_frac * z`` (z standard normal) and a
        uniform in [0, 1) for dropout, the next sample of each robot's own stream."""
        if self._safe == 0:
            self._refill()
        self._safe -= 1
        at = self._at[idx]
        self._at[idx] = at + 1
        return self._gain_u[at]

    def _refill(self) -> None:
        """Draw a new block for every robot whose block is used up (a block is used in order, so
        when it is drawn does not change the numbers); afterwards every robot has a sample left."""
        left = self._end - self._at
        for i in np.flatnonzero(left == 0).tolist():
            g = self._rngs[i]
            rows = slice(i * _NOISE_BLOCK, (i + 1) * _NOISE_BLOCK)
            self._gain_u[rows, 0] = 1.0 + self._frac * g.standard_normal(_NOISE_BLOCK)
            self._gain_u[rows, 1] = g.random(_NOISE_BLOCK)
            self._at[i] = rows.start
            left[i] = _NOISE_BLOCK
        self._safe = int(left.min())

    # ------------------------------------------------------------------ numpy backend
    # Arrays below keep the sensor axis (m) last and contiguous, and reduce over leading axes (rays,
    # candidates): numpy reduces short trailing axes many times slower.
    def _numpy_distances(self, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        world = self.world
        pos = world.positions()
        every = idx is self._all
        head = world.heading_vectors() if every else world.heading_vectors()[idx]  # (m, 2)
        org = (pos if every else pos[idx]) + world.radius_m * head  # (m, 2) sensor positions
        org_t = org.T  # (2, m): x row, y row
        # (2, rays, m): x components of every ray, then y components; ray k is the heading turned by offset k.
        u = (self._rot @ head.T).reshape(2, self._nrays, idx.size)
        with np.errstate(divide="ignore", invalid="ignore"):
            wall = self._wall_distances(org_t, u)
            if world.n * idx.size <= DENSE_MAX_PAIRS:
                near, who = self._hits_dense(idx, org_t, u, pos)
            else:
                ox, oy = org_t
                ux, uy = u
                if world.n < KDTREE_MIN_ROBOTS:
                    near, who = self._hits_cone(idx, ox, oy, head, ux, uy, pos, wall)
                else:
                    near, who = self._hits_pruned(idx, ox, oy, head, ux, uy, pos, wall)
        cap = np.minimum(wall, self._range)
        hit = np.where(near < cap, who, _NONE)
        return np.minimum(near, cap), hit

    def _wall_distances(self, org_t: np.ndarray, u: np.ndarray) -> np.ndarray:
        """(m,) distance from each sensor to the wall along its nearest ray, metres, at least 0.

        ``org_t`` (2, m) are the sensors' x and y, ``u`` (2, rays, m) the rays' x and y components.
        A ray that starts beyond a face and points further out gives a negative value, clamped to 0.
        Call under ``np.errstate(divide="ignore", invalid="ignore")``.
        """
        # Distance to the face ahead along each axis: (W - o) / u for u > 0, -o / u for u < 0, and no
        # face ahead (inf) for u = +-0, whose quotient would be +-inf or nan by the sign of W h - o.
        t = (self._size * np.heaviside(u, 0.5) - org_t[:, None, :]) / u
        t[u == 0] = np.inf
        return np.maximum(np.minimum.reduce(np.fmin(t[0], t[1]), axis=0), 0.0)

    def _self_offsets(self, idx: np.ndarray) -> np.ndarray:
        """(n, m): -radius**2, and inf at (idx[j], j) so that a sensor never sees its own robot."""
        r = self.world.radius_m
        off = np.full((self.world.n, idx.size), -(r * r))
        off[idx, np.arange(idx.size)] = np.inf
        return off

    def _hits_dense(
        self, idx: np.ndarray, org_t: np.ndarray, u: np.ndarray, pos: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Nearest body hit per sensor, every ray against every robot: (distance, robot index), inf
        where none (the index is then meaningless). ``org_t`` (2, m) sensors, ``u`` (2, rays, m) rays.
        The same arithmetic as :meth:`_hits` in fewer whole-array calls (at 8 robots the cost is per
        call, not per robot). Call under ``np.errstate(invalid="ignore")``."""
        d = pos.T.copy()[:, :, None] - org_t[:, None, :]  # (2, n, m) centre offsets (contiguous: faster)
        sq = d * d
        if idx is self._all:
            if self._self_all is None:
                self._self_all = self._self_offsets(idx)
            off = self._self_all
        else:
            off = self._self_offsets(idx)
        cc = sq[0] + sq[1] + off  # (n, m) squared centre distance minus r**2; inf for the sensor's own robot
        b = d[:, None] * u[:, :, None]  # (2, rays, n, m)
        b = b[0] + b[1]  # (rays, n, m) projections of the centres on every ray
        t = b * b  # the entry distance b - sqrt(b**2 - cc), as in _entry
        t -= cc
        np.sqrt(t, out=t)  # nan where the ray's line misses the circle
        np.subtract(b, t, out=t)
        t = np.minimum.reduce(np.where(t >= 0, t, np.inf), axis=0)  # (n, m) nearest ray ahead
        t[cc < 0] = 0.0  # sensor inside that body: blocked at 0
        return np.minimum.reduce(t, axis=0), t.argmin(axis=0)

    def _hits(
        self,
        idx: np.ndarray,
        ox: np.ndarray,
        oy: np.ndarray,
        ux: np.ndarray,
        uy: np.ndarray,
        cx: np.ndarray,
        cy: np.ndarray,
        cand: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Nearest body hit per sensor among candidates: (distance, robot index), inf where none (the
        index is then meaningless). ``cand`` (k, m) are the robots tested against sensor j's rays
        (column j), centred at ``cx``, ``cy`` (k, m). The sensor's own robot is skipped. Call under
        ``np.errstate(invalid="ignore")``."""
        r = self.world.radius_m
        cols = np.arange(idx.size)
        dx, dy = cx - ox, cy - oy  # (k, m)
        cc = dx * dx + dy * dy - r * r  # squared centre distance minus squared radius
        cc[cand == idx] = np.inf  # never the robot itself
        b = dx * ux[:, None, :] + dy * uy[:, None, :]  # (rays, k, m) projections on every ray
        t = _entry(b, cc).min(axis=0)  # (k, m) nearest ray
        t[cc < 0] = 0.0  # sensor inside that body: blocked at 0
        k = t.argmin(axis=0)
        return t[k, cols], cand[k, cols]

    def _hits_cone(
        self,
        idx: np.ndarray,
        ox: np.ndarray,
        oy: np.ndarray,
        head: np.ndarray,
        ux: np.ndarray,
        uy: np.ndarray,
        pos: np.ndarray,
        wall: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Nearest body hit per sensor: a cone test on every (robot, sensor) pair, then rays.

        Each sensor's nearest robot in the cone is ray-tested first; a hit bounds the answer, and only
        cone robots whose surface is no farther than that bound (or the wall) are ray-tested after it.
        In a pile that leaves one or two robots per sensor instead of everything in the cone.
        """
        r, m = self.world.radius_m, idx.size
        cols = np.arange(m)
        px, py = pos[:, 0], pos[:, 1]
        dx = px[:, None] - ox  # (n, m)
        dy = py[:, None] - oy
        ok = self._in_cone(dx, dy, head[:, 0], head[:, 1])
        ok[idx, cols] = False  # never the robot itself
        d2 = np.where(ok, dx * dx + dy * dy, np.inf)
        j = d2.argmin(axis=0)  # nearest robot in each cone (any robot where the cone is empty)
        first, _ = self._hits(idx, ox, oy, ux, uy, px[j][None, :], py[j][None, :], j[None, :])
        bound = np.minimum(first, wall) + r  # no robot centred farther than this can be nearer
        qj, qi = np.nonzero(d2 <= (bound * bound)[None, :])
        return self._pair_hits(m, qi, qj, dx[qj, qi], dy[qj, qi], ux, uy)

    def _in_cone(self, dx: np.ndarray, dy: np.ndarray, hx: np.ndarray, hy: np.ndarray) -> np.ndarray:
        """Whether a circle at offset (dx, dy) from a sensor heading (hx, hy) can touch its cone: it lies
        ahead of the sensor (beyond -r along the heading) and within r of the cone's sector."""
        r = self.world.radius_m
        f = dx * hx + dy * hy
        lat = np.abs(dx * hy - dy * hx)
        return (f >= -r) & (lat <= f * self._tan_half + r / self._cos_half)

    def _pair_hits(
        self, m: int, qi: np.ndarray, qj: np.ndarray, dx: np.ndarray, dy: np.ndarray, ux: np.ndarray, uy: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Nearest hit per sensor over (sensor qi, robot qj, offset dx, dy) pairs: (distance, robot), inf
        and -1 where none. ``ux``, ``uy`` are (rays, m). Call under ``np.errstate(invalid="ignore")``."""
        r = self.world.radius_m
        near = np.full(m, np.inf)
        who = np.full(m, -1, dtype=np.intp)
        if qi.size == 0:
            return near, who
        cc = dx * dx + dy * dy - r * r
        t = _entry(dx * ux[:, qi] + dy * uy[:, qi], cc).min(axis=0)  # (pairs,) nearest ray
        t[cc < 0] = 0.0  # sensor inside that body: blocked at 0
        np.minimum.at(near, qi, t)
        win = np.flatnonzero(t == near[qi])
        who[qi[win]] = qj[win]
        return near, who

    def _hits_pruned(
        self,
        idx: np.ndarray,
        ox: np.ndarray,
        oy: np.ndarray,
        head: np.ndarray,
        ux: np.ndarray,
        uy: np.ndarray,
        pos: np.ndarray,
        wall: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Nearest body hit per sensor for large swarms, in two stages sharing one cKDTree.

        1. Each sensor's ``KNN`` nearest robots. The result is final when it is no farther than the
           k-th neighbour's surface: no other body can be nearer (settles nearly every sensor in a pile).
        2. For the rest, every robot in the smallest disc containing the cone that passes a cone test.
        """
        r, n = self.world.radius_m, self.world.n
        tree = cKDTree(pos)
        px, py = pos[:, 0], pos[:, 1]
        k = min(KNN, n)
        dist, cand = tree.query(np.column_stack([ox, oy]), k=k)
        dist = dist.reshape(idx.size, k)
        cand = np.ascontiguousarray(cand.reshape(idx.size, k).T)  # (k, m)
        near, who = self._hits(idx, ox, oy, ux, uy, px[cand], py[cand], cand)
        if k == n:
            return near, who
        todo = np.flatnonzero(np.minimum(near, wall) > dist[:, -1] - r)
        if todo.size == 0:
            return near, who

        hx, hy = head[todo, 0], head[todo, 1]
        tox, toy = ox[todo], oy[todo]
        centres = np.column_stack([tox + self._ball_ahead * hx, toy + self._ball_ahead * hy])
        pairs = cKDTree(centres).sparse_distance_matrix(tree, self._ball_r, output_type="ndarray")
        qi = pairs["i"].astype(np.intp)
        qj = pairs["j"].astype(np.intp)
        dx = px[qj] - tox[qi]
        dy = py[qj] - toy[qi]
        keep = np.flatnonzero(self._in_cone(dx, dy, hx[qi], hy[qi]) & (qj != idx[todo][qi]))
        qi, qj = qi[keep], qj[keep]
        near2, who2 = self._pair_hits(todo.size, qi, qj, dx[keep], dy[keep], ux[:, todo], uy[:, todo])
        better = near2 < near[todo]
        near[todo] = np.where(better, near2, near[todo])
        who[todo] = np.where(better, who2, who[todo])
        return near, who

    # ------------------------------------------------------------------ pymunk backend
    def _pymunk_distances(self, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        world = self.world
        L = self.range_m
        org = self.origins(idx)
        theta = world.headings()[idx]
        dist = np.full(idx.size, L)
        hit = np.full(idx.size, -1, dtype=np.intp)
        space = world.space
        for row, (i, (x, y), th) in enumerate(zip(idx.tolist(), org.tolist(), theta.tolist())):
            filt = pymunk.ShapeFilter(group=i + 1)
            for off in self.ray_offsets_rad.tolist():
                a = th + off
                end = (x + L * math.cos(a), y + L * math.sin(a))
                q = space.segment_query_first((x, y), end, 0.0, filt)
                if q is not None and q.alpha * L < dist[row]:
                    dist[row] = q.alpha * L
                    hit[row] = self._shape_index.get(q.shape, -1)
        return dist, hit


def _entry(b: np.ndarray, cc: np.ndarray) -> np.ndarray:
    """Distance along unit rays to where they enter circles ahead of them; inf for a miss.

    ``b`` is the projection of the circle centre (relative to the ray origin) on the ray and ``cc`` the
    squared centre distance minus the squared radius (>= 0: the origin is outside the circle; callers
    handle cc < 0). Call under ``np.errstate(invalid="ignore")``.
    """
    t = b - np.sqrt(b * b - cc)  # nan when the ray's line misses the circle, < 0 when it lies behind
    return np.where(t >= 0, t, np.inf)  # nan compares False: a miss
