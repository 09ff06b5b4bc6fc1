"""The forward time-of-flight sensor: a cone of rays from the robot's front edge, with noise.

Geometry. Robot i's sensor sits on its body edge at ``p_i + radius * h_i`` (``h_i`` the unit heading).
``rays`` rays leave it at angles evenly spread over ``fov_deg`` around the heading (``rays = 1``: one
ray along the heading), each ``range_m`` long. A ray stops at the first robot body (a circle) or at an
arena wall (the inner faces x = 0, x = width_m, y = 0, y = height_m). The true distance is the nearest
stop over all rays, measured from the sensor, or ``range_m`` when nothing lies within range. Because
every ray leaves the body outwards (the half-cone is below 90 degrees), a robot never sees itself; a
sensor that starts inside another body or a wall (contacts overlap by at most pymunk's slop) reads 0.

Reading. ``d + noise_frac * d * z`` with z standard normal, clipped to [0, range_m], rounded to
``quantum_m``; with probability ``dropout_p`` the sample is lost and reads ``range_m``. A reading with
nothing in range is exactly ``range_m``. Robot i's z and dropout draws come from its own Generator,
buffered in blocks, so adding robots or reading robots in another order never changes robot i's noise.

Backends. ``"numpy"`` (the default, fastest at 8, 100 and 1000 robots; see docs/world.md) intersects
rays with circles and walls analytically, pruning candidate robots by a bounding disc of the cone
(brute force for small swarms, a scipy cKDTree above ``KDTREE_MIN_ROBOTS``) and then by the cone
itself. ``"pymunk"`` runs one ``segment_query_first`` per ray; it is the reference the numpy backend is
tested against, and it differs only where a sensor starts inside another body (pymunk ignores that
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

#: Swarms at least this large prune candidate robots with a cKDTree; smaller ones test every pair.
KDTREE_MIN_ROBOTS = 64
#: Nearest robots tested per sensor in the first pruning stage.
KNN = 6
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
        # head (m, 2) @ _rot (2, 2 * rays) gives every ray direction: the heading rotated by each offset.
        self._rot = np.stack([np.column_stack([co, so]).ravel(), np.column_stack([-so, co]).ravel()])
        self._tan_half, self._cos_half = math.tan(half), math.cos(half)
        # Smallest disc (centre at distance `_ball_ahead` along the heading) that contains the cone.
        r = world.radius_m
        L = self.range_m
        enc_mid = L * math.sqrt(max(0.25, 1.25 - math.cos(half)))
        self._ball_ahead, self._ball_r = (L / 2, enc_mid + r) if enc_mid < L else (0.0, L + r)
        self._half = np.array([world.width_m / 2, world.height_m / 2])
        self._rngs = list(noise_rngs)
        self._noisy = config.noise_frac > 0 or config.dropout_p > 0
        n = world.n
        self._z = np.zeros((n, _NOISE_BLOCK))
        self._u = np.zeros((n, _NOISE_BLOCK))
        self._cursor = np.full(n, _NOISE_BLOCK, dtype=np.intp)  # all empty: filled on first read
        self._shape_index = {shape: i for i, shape in enumerate(world.shapes)}

    # ------------------------------------------------------------------ public API
    def read(self, robots: np.ndarray) -> np.ndarray:
        """Noisy readings, metres, for the distinct robot indices ``robots`` (one sample each)."""
        idx = np.asarray(robots, dtype=np.intp).reshape(-1)
        d, _ = self.true_distances(idx)
        cfg = self.config
        L = self.range_m
        if self._noisy:
            z, u = self._draw(idx)
            d = np.where(d < L, d * (1.0 + cfg.noise_frac * z), L)
            d = np.maximum(d, 0.0)
        if cfg.quantum_m > 0:
            d = np.round(d / cfg.quantum_m) * cfg.quantum_m
        d = np.minimum(d, L)
        if cfg.dropout_p > 0:
            d[u < cfg.dropout_p] = L
        return d

    def true_distances(self, robots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(distance_m, hit_robot) for robot indices ``robots``, noiseless.

        ``distance_m`` is the nearest stop of any ray (``range_m`` if none); ``hit_robot`` is the index
        of the robot that stopped it, or -1 for a wall or nothing in range.
        """
        idx = np.asarray(robots, dtype=np.intp).reshape(-1)
        if idx.size == 0:
            return np.zeros(0), np.zeros(0, dtype=np.intp)
        if self.backend == "pymunk":
            return self._pymunk_distances(idx)
        return self._numpy_distances(idx)

    def origins(self, robots: np.ndarray) -> np.ndarray:
        """(m, 2) sensor positions (front body edge), metres."""
        idx = np.asarray(robots, dtype=np.intp).reshape(-1)
        return self.world.positions()[idx] + self.world.radius_m * self.world.heading_vectors()[idx]

    # ------------------------------------------------------------------ noise
    def _draw(self, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        cur = self._cursor[idx]
        empty = idx[cur >= _NOISE_BLOCK]
        if empty.size:
            for i in empty.tolist():
                g = self._rngs[i]
                self._z[i] = g.standard_normal(_NOISE_BLOCK)
                self._u[i] = g.random(_NOISE_BLOCK)
            self._cursor[empty] = 0
            cur = self._cursor[idx]
        self._cursor[idx] = cur + 1
        return self._z[idx, cur], self._u[idx, cur]

    # ------------------------------------------------------------------ numpy backend
    def _numpy_distances(self, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        world = self.world
        L, r = self.range_m, world.radius_m
        pos = world.positions()
        head = world.heading_vectors()[idx]  # (m, 2)
        org = pos[idx] + r * head  # (m, 2) sensor positions
        rays = (head @ self._rot).reshape(idx.size, -1, 2)  # (m, rays, 2) unit directions
        with np.errstate(divide="ignore", invalid="ignore"):
            best = self._wall_distances(org, rays)
            if world.n < KDTREE_MIN_ROBOTS:
                near, who = self._hits(idx, org, rays, pos, None)
            else:
                near, who = self._hits_pruned(idx, org, head, rays, pos, best)
        body = near < best
        best = np.minimum(np.where(body, near, best), L)
        hit = np.where(body & (best < L), who, -1)
        return best, hit

    def _wall_distances(self, org: np.ndarray, rays: np.ndarray) -> np.ndarray:
        """(m,) distance from each sensor to the wall along its nearest ray, metres, at least 0.

        Along one axis a ray from inside meets the face ahead at half/|u| - (o - centre)/u; a ray that
        starts beyond a face and points further out gives a negative value, clamped to 0.
        Call under ``np.errstate(divide="ignore", invalid="ignore")``.
        """
        half = self._half
        inv = 1.0 / rays
        t = half * np.abs(inv) - (org - half)[:, None, :] * inv  # nan only where u = 0 mid-arena
        return np.maximum(np.fmin.reduce(t, axis=2).min(axis=1), 0.0)

    def _hits(
        self, idx: np.ndarray, org: np.ndarray, rays: np.ndarray, pos: np.ndarray, cand: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Nearest body hit per sensor (distance, robot index; inf, -1 for none), testing every ray
        against every robot, or against the robots ``cand`` (m, k) when given. The sensor's own robot
        is skipped. Call under ``np.errstate(invalid="ignore")``."""
        r = self.world.radius_m
        rows = np.arange(idx.size)
        if cand is None:
            d = pos[None, :, :] - org[:, None, :]  # (m, n, 2)
        else:
            d = pos[cand] - org[:, None, :]  # (m, k, 2)
        cc = (d * d).sum(axis=2) - r * r  # (m, k): squared distance minus squared radius
        if cand is None:
            cc[rows, idx] = np.inf  # never the robot itself
        else:
            cc[cand == idx[:, None]] = np.inf
        t = _entry(d @ rays.transpose(0, 2, 1), cc[:, :, None]).min(axis=2)  # (m, k) nearest ray
        t = np.where(cc < 0, 0.0, t)  # sensor inside that body: blocked at 0
        k = t.argmin(axis=1)
        near = t[rows, k]
        who = k if cand is None else cand[rows, k]
        return near, np.where(near < np.inf, who, -1)

    def _hits_pruned(
        self, idx: np.ndarray, org: np.ndarray, head: np.ndarray, rays: np.ndarray, pos: np.ndarray, wall: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Nearest body hit per sensor for large swarms, in two stages sharing one cKDTree.

        Stage 1 tests each sensor's ``KNN`` nearest robots; a result is final when it is no farther than
        the k-th neighbour's distance minus the radius (no other body can be nearer). Stage 2 takes the
        rest and tests every robot in the smallest disc around the cone that survives the cone test.
        """
        r = self.world.radius_m
        n, m = self.world.n, idx.size
        tree = cKDTree(pos)
        k = min(KNN, n)
        dist, cand = tree.query(org, k=k)
        near, who = self._hits(idx, org, rays, pos, cand)
        if k == n:
            return near, who
        todo = np.flatnonzero(np.minimum(near, wall) > dist[:, -1] - r)
        if todo.size == 0:
            return near, who
        centres = org[todo] + self._ball_ahead * head[todo]
        pairs = cKDTree(centres).sparse_distance_matrix(tree, self._ball_r, output_type="ndarray")
        qi = pairs["i"].astype(np.intp)
        qj = pairs["j"].astype(np.intp)
        d = pos[qj] - org[todo][qi]
        h = head[todo][qi]
        # Keep only circles within r of the cone: ahead of the sensor and close to its sector.
        f = (d * h).sum(axis=1)
        lat = np.abs(d[:, 0] * h[:, 1] - d[:, 1] * h[:, 0])
        keep = np.flatnonzero((f >= -r) & (lat <= f * self._tan_half + r / self._cos_half) & (qj != idx[todo][qi]))
        if keep.size == 0:
            return near, who
        qi, qj, d = qi[keep], qj[keep], d[keep]
        cc = (d * d).sum(axis=1) - r * r
        t = _entry(np.einsum("pc,pkc->pk", d, rays[todo][qi]), cc[:, None]).min(axis=1)
        t[cc < 0] = 0.0
        near2 = np.full(todo.size, np.inf)
        np.minimum.at(near2, qi, t)
        who2 = np.full(todo.size, -1, dtype=np.intp)
        win = np.flatnonzero(t == near2[qi])
        who2[qi[win]] = qj[win]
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
