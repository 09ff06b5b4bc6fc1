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

Backends. ``"numpy"`` (the default; the fastest at 8, 100 and 1000 robots, see docs/world.md)
intersects every ray analytically with the circles and the four wall lines, by one of three paths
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


class TofSensor:
    """Time-of-flight sensors of every robot in ``world``; ``noise_rngs`` holds one Generator per robot."""

    def __init__(
        self,
        config: SensorConfig,
        world: World,
        noise_rngs: Sequence[np.random.Generator],
        *,
        backend: Literal["numpy", "pymunk"] = "numpy",
    ):
        if len(noise_rngs) != world.n:
            raise ValueError(f"need one noise Generator per robot ({world.n}), got {len(noise_rngs)}")
        if backend not in ("numpy", "pymunk"):
            raise ValueError(f"unknown sensor backend {backend!r}; expected 'numpy' or 'pymunk'")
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
        self._half_col = np.repeat([world.width_m / 2, world.height_m / 2], config.rays)[:, None]
        self._rngs = list(noise_rngs)
        self._frac, self._dropout, self._quantum = config.noise_frac, config.dropout_p, config.quantum_m
        self._noisy = config.noise_frac > 0 or config.dropout_p > 0
        n = world.n
        self._zu = np.zeros((n, _NOISE_BLOCK, 2))
        self._cursor = np.full(n, _NOISE_BLOCK, dtype=np.intp)  # all empty: filled on first read
        self._shape_index = {shape: i for i, shape in enumerate(world.shapes)}
        # True distances of the current tick (the world only changes when it steps).
        self._cache_step = -1
        self._cached = np.zeros(n, dtype=bool)
        self._dist = np.zeros(n)
        self._hit = np.zeros(n, dtype=np.intp)

    # ------------------------------------------------------------------ public API
    def read(self, robots: np.ndarray, return_hit: bool = False) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """Noisy readings, metres, for the distinct robot indices ``robots`` (one sample each).

        With ``return_hit``, also the robot each reading saw: its index, or -1 for a wall, nothing in
        range, a lost sample or a reading that came out at ``range_m`` (for robot-only detection).
        """
        idx = np.asarray(robots, dtype=np.intp).reshape(-1)
        d, hit = self.true_distances(idx)  # fancy-indexed copies: safe to modify
        L = self.range_m
        if idx.size == 0:
            return (d, hit) if return_hit else d
        if self._noisy:
            zu = self._draw(idx)
            d = np.maximum(np.where(d < L, d * (1.0 + self._frac * zu[:, 0]), L), 0.0)
        if self._quantum > 0:
            d = np.round(d / self._quantum) * self._quantum
        d = np.minimum(d, L)
        if self._dropout > 0:
            d[zu[:, 1] < self._dropout] = L
        if return_hit:
            return d, np.where(d < L, hit, -1)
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
        compute = self._pymunk_distances if self.backend == "pymunk" else self._numpy_distances
        fresh = self.world.steps != self._cache_step  # the world moved: forget the last tick's distances
        self._cache_step = self.world.steps
        if self.world.n <= _ALL_AT_ONCE:  # as cheap as a few: everyone at once, for the tick's later calls
            if fresh:
                self._dist, self._hit = compute(np.arange(self.world.n))
        else:
            if fresh:
                self._cached[:] = False
            need = idx[~self._cached[idx]]
            if need.size:
                self._dist[need], self._hit[need] = compute(need)
                self._cached[need] = True
        return self._dist[idx], self._hit[idx]

    def origins(self, robots: np.ndarray) -> np.ndarray:
        """(m, 2) sensor positions (front body edge), metres."""
        idx = np.asarray(robots, dtype=np.intp).reshape(-1)
        return self.world.positions()[idx] + self.world.radius_m * self.world.heading_vectors()[idx]

    # ------------------------------------------------------------------ noise
    def _draw(self, idx: np.ndarray) -> np.ndarray:
        """(m, 2): a standard normal (noise) and a uniform in [0, 1) (dropout) per robot read."""
        cur = self._cursor[idx]
        if cur.max() >= _NOISE_BLOCK:
            for i in idx[cur >= _NOISE_BLOCK].tolist():
                g = self._rngs[i]
                self._zu[i, :, 0] = g.standard_normal(_NOISE_BLOCK)
                self._zu[i, :, 1] = g.random(_NOISE_BLOCK)
                self._cursor[i] = 0
            cur = self._cursor[idx]
        self._cursor[idx] = cur + 1
        return self._zu[idx, cur]

    # ------------------------------------------------------------------ numpy backend
    # Arrays below keep the sensor axis (m) last and contiguous, and reduce over leading axes (rays,
    # candidates): numpy reduces short trailing axes many times slower.
    def _numpy_distances(self, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        world = self.world
        L, r = self.range_m, world.radius_m
        pos = world.positions()
        head = world.heading_vectors()[idx]  # (m, 2)
        org = pos[idx] + r * head  # (m, 2) sensor positions
        ox, oy = org.T
        u = self._rot @ head.T  # (2 * rays, m): x components of every ray, then y components
        ux, uy = u[: self._nrays], u[self._nrays :]
        with np.errstate(divide="ignore", invalid="ignore"):
            wall = self._wall_distances(org, u)
            if world.n * idx.size <= DENSE_MAX_PAIRS:
                near, who = self._hits(idx, ox, oy, ux, uy, pos[:, 0][:, None], pos[:, 1][:, None])
            elif world.n < KDTREE_MIN_ROBOTS:
                near, who = self._hits_cone(idx, ox, oy, head, ux, uy, pos, wall)
            else:
                near, who = self._hits_pruned(idx, ox, oy, head, ux, uy, pos, wall)
        cap = np.minimum(wall, L)
        hit = np.where(near < cap, who, -1)
        return np.minimum(near, cap), hit

    def _wall_distances(self, org: np.ndarray, u: np.ndarray) -> np.ndarray:
        """(m,) distance from each sensor to the wall along its nearest ray, metres, at least 0.

        ``org`` (m, 2) are the sensors, ``u`` (2 * rays, m) the ray x components, then y components.
        A ray that starts beyond a face and points further out gives a negative value, clamped to 0.
        Call under ``np.errstate(divide="ignore", invalid="ignore")``.
        """
        o = np.repeat(org.T, self._nrays, axis=0)  # (2 * rays, m), matching u
        # Distance to the face ahead along each axis: (W - o) / u for u > 0, -o / u for u < 0.
        t = (self._half_col * (1.0 + np.sign(u)) - o) / u  # +-inf or nan where u = 0
        return np.maximum(np.fmin(t[: self._nrays], t[self._nrays :]).min(axis=0), 0.0)

    def _hits(
        self,
        idx: np.ndarray,
        ox: np.ndarray,
        oy: np.ndarray,
        ux: np.ndarray,
        uy: np.ndarray,
        cx: np.ndarray,
        cy: np.ndarray,
        cand: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Nearest body hit per sensor: (distance, robot index), inf where none (the index is then
        meaningless). ``cx``, ``cy`` (k, m) are the centres tested against sensor j's rays (column j):
        every robot (k = n, index = row) or ``cand`` (k, m) robot indices. The sensor's own robot is
        skipped. Call under ``np.errstate(invalid="ignore")``."""
        r = self.world.radius_m
        m = idx.size
        cols = np.arange(m)
        dx, dy = cx - ox, cy - oy  # (k, m)
        cc = dx * dx + dy * dy - r * r  # squared centre distance minus squared radius
        if cand is None:
            cc[idx, cols] = np.inf  # never the robot itself
        else:
            cc[cand == idx] = np.inf
        b = dx * ux[:, None, :] + dy * uy[:, None, :]  # (rays, k, m) projections on every ray
        t = _entry(b, cc).min(axis=0)  # (k, m) nearest ray
        t[cc < 0] = 0.0  # sensor inside that body: blocked at 0
        k = t.argmin(axis=0)
        near = t[k, cols]
        return near, (k if cand is None else cand[k, cols])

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
