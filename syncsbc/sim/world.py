"""The physical world: a walled pymunk arena in which robots drive as unicycles.

Units are SI throughout: metres, seconds, kilograms, radians. The arena's inner faces are the lines
x = 0, x = width_m, y = 0 and y = height_m (walls are static segments of radius ``wall_thickness_m``
lying just outside). Each robot is a dynamic circle pulled towards its commanded motion by pymunk's
top-down pattern: a kinematic *control body* carries the desired velocity, and a PivotJoint (linear)
plus a GearJoint (angular) with ``max_bias = 0`` correct only the velocity error, with at most
``max_force_n`` and ``max_torque_nm``. The drive therefore behaves like force-limited wheel traction:
contacts with walls and other robots are resolved by the solver, a robot pushing into a pile stalls
instead of being teleported through it, and no velocity is ever forced onto a body.

The kernel calls :meth:`World.set_commands` and :meth:`World.step`; reads (:meth:`positions`,
:meth:`headings`, ...) return arrays cached after each step (do not modify them).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import pymunk

from ..scenario.world import ArenaConfig, PhysicsConfig, RobotsConfig
from . import world_compiled

try:  # pymunk >= 7: batched get/set of body state; the per-body loop below is the fallback.
    from pymunk import batch as _batch

    _HAVE_BATCH = hasattr(_batch, "set_space_bodies") and hasattr(_batch, "get_body_layout")
except ImportError:  # pragma: no cover - depends on the installed pymunk
    _batch = None
    _HAVE_BATCH = False

#: Overlap pymunk tolerates before pushing bodies apart, metres (pymunk's default 0.1 assumes pixels).
COLLISION_SLOP_M = 2e-4
#: Coulomb friction coefficient of robot-robot and robot-wall contacts (smooth plastic shells).
FRICTION = 0.3
#: Ticks by which the drive direction leads the heading: the middle of the next position update.
DRIVE_LEAD_STEPS = 1.5
_TWO_PI = 2 * math.pi
#: Noise draws buffered per robot and component (a speed knob; it does not change the numbers).
_NOISE_BLOCK = 256


def limit_commands(
    v_mps: np.ndarray, omega_radps: np.ndarray, robots: RobotsConfig
) -> tuple[np.ndarray, np.ndarray]:
    """Unicycle commands limited by the drive, keeping each command's turning radius.

    Wheel linear speeds are v -/+ omega * track / 2; when either exceeds ``max_speed_mps`` or
    ``|omega|`` exceeds ``max_omega_radps``, v and omega are scaled down together by the same factor.
    """
    v = np.asarray(v_mps, dtype=float)
    w = np.asarray(omega_radps, dtype=float)
    return _limit(v, w, robots.max_speed_mps, robots.max_omega_radps, robots.wheel_track_m / 2)


def _limit(v: np.ndarray, w: np.ndarray, vmax: float, wmax: float, half_track: float) -> tuple[np.ndarray, np.ndarray]:
    if v.ndim == 1 and _within_limits(v, w, vmax, wmax, half_track):
        return v.copy(), w.copy()  # k below is exactly 1 then: the common case, cheaper
    aw = np.abs(w)
    wheel = np.abs(v) + aw * half_track  # = max(|v_l|, |v_r|)
    k = np.minimum(vmax / np.maximum(wheel, vmax), wmax / np.maximum(aw, wmax))  # 1 when within limits
    return v * k, w * k


def _within_limits(v: np.ndarray, w: np.ndarray, vmax: float, wmax: float, half_track: float) -> bool:
    """Whether every command is finite and within both limits (NaN fails every comparison)."""
    aw = np.abs(w)
    wheel = np.abs(v) + aw * half_track
    return bool(np.maximum.reduce(wheel, initial=0.0) <= vmax and np.maximum.reduce(aw, initial=0.0) <= wmax)


def _as_index(rows: list[int]) -> slice | np.ndarray:
    """``rows`` as a slice when they are evenly spaced and increasing (cheap views), else an index array."""
    if len(rows) > 1:
        step = rows[1] - rows[0]
        if step > 0 and all(b - a == step for a, b in zip(rows, rows[1:])):
            return slice(rows[0], rows[-1] + 1, step)
    elif rows:
        return slice(rows[0], rows[0] + 1)
    return np.array(rows, dtype=np.intp)


class World:
    """Walled arena with ``n`` force-limited unicycle robots (pymunk).

    ``poses`` is (n, 3) of (x_m, y_m, theta_rad) from :func:`syncsbc.sim.placement.initial_poses`;
    ``actuation_rngs`` holds one Generator per robot for actuation noise (used only when the
    configured noise is non-zero). ``steps`` counts the ticks taken.
    """

    def __init__(
        self,
        arena: ArenaConfig,
        robots: RobotsConfig,
        physics: PhysicsConfig,
        poses: np.ndarray,
        actuation_rngs: Sequence[np.random.Generator],
        *,
        use_batch: bool | None = None,
    ):
        n = robots.count
        poses = np.asarray(poses, dtype=float)
        if poses.shape != (n, 3):
            raise ValueError(f"poses must have shape ({n}, 3), got {poses.shape}")
        if len(actuation_rngs) != n:
            raise ValueError(f"need one actuation Generator per robot ({n}), got {len(actuation_rngs)}")
        if robots.max_speed_mps * physics.dt_s >= robots.radius_m:
            raise ValueError(
                f"max_speed_mps x dt_s = {robots.max_speed_mps * physics.dt_s:.3f} m per step is not below the "
                f"body radius {robots.radius_m} m: robots could tunnel through each other; use a smaller dt_s"
            )
        self.n = n
        self.width_m, self.height_m = arena.size_for(n)
        self.radius_m = robots.radius_m
        self.dt_s = physics.dt_s
        self._robots = robots
        self._noise = robots.actuation_noise
        self._rngs = list(actuation_rngs)
        self._noisy = self._noise.linear_std_mps > 0 or self._noise.angular_std_radps > 0
        self._limits = (robots.max_speed_mps, robots.max_omega_radps, robots.wheel_track_m / 2)
        self._batch = _HAVE_BATCH if use_batch is None else (use_batch and _HAVE_BATCH)
        self._lead_s = DRIVE_LEAD_STEPS * self.dt_s  # how far ahead the drive aims, seconds

        space = pymunk.Space()
        space.iterations = physics.iterations
        space.gravity = (0.0, 0.0)
        space.collision_slop = COLLISION_SLOP_M
        self.space = space
        self._add_walls(arena.wall_thickness_m)

        moment = pymunk.moment_for_circle(robots.mass_kg, 0.0, robots.radius_m)
        self._bodies: list[pymunk.Body] = []
        self._controls: list[pymunk.Body] = []
        self.shapes: list[pymunk.Circle] = []
        for i, (x, y, th) in enumerate(poses):
            control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            control.position = (x, y)
            body = pymunk.Body(robots.mass_kg, moment)
            body.position = (x, y)
            body.angle = th
            shape = pymunk.Circle(body, robots.radius_m)
            shape.friction = FRICTION
            shape.elasticity = 0.0
            # A group per robot lets a sensor query skip its own body; distinct groups still collide.
            shape.filter = pymunk.ShapeFilter(group=i + 1)
            pivot = pymunk.PivotJoint(control, body, (0.0, 0.0), (0.0, 0.0))
            pivot.max_bias = 0.0
            pivot.max_force = robots.max_force_n
            gear = pymunk.GearJoint(control, body, 0.0, 1.0)
            gear.max_bias = 0.0
            gear.max_force = robots.max_torque_nm
            space.add(control, body, shape, pivot, gear)
            self._bodies.append(body)
            self._controls.append(control)
            self.shapes.append(shape)

        self.steps = 0  # ticks taken; readers key per-tick caches on it
        self._v_cmd = np.zeros(n)
        self._w_cmd = np.zeros(n)
        self._noise_buf = np.zeros((n, 2, 0))
        self._noise_at = 0
        if self._batch:
            self._init_batch()
        self._read_state()

    # ------------------------------------------------------------------ construction helpers
    def _add_walls(self, t: float) -> None:
        w, h = self.width_m, self.height_m
        sb = self.space.static_body
        corners = [(-t, -t), (w + t, -t), (w + t, h + t), (-t, h + t)]
        self.walls = []
        for a, b in zip(corners, corners[1:] + corners[:1]):
            seg = pymunk.Segment(sb, a, b, t)
            seg.friction = FRICTION
            seg.elasticity = 0.0
            self.walls.append(seg)
        self.space.add(*self.walls)

    def _init_batch(self) -> None:
        F = _batch.BodyFields
        self._fields_get = F.BODY_ID | F.ANGLE | F.POSITION | F.VELOCITY | F.ANGULAR_VELOCITY
        self._fields_set = F.VELOCITY | F.ANGULAR_VELOCITY
        lay = _batch.get_body_layout(self._fields_get)
        self._get_stride = lay.float_stride
        # Columns of a get record holding angle, x, y, vx, vy, omega (a slice when contiguous).
        self._get_cols = _as_index(
            [lay[F.ANGLE][0], lay[F.POSITION][0], lay[F.POSITION][0] + 1,
             lay[F.VELOCITY][0], lay[F.VELOCITY][0] + 1, lay[F.ANGULAR_VELOCITY][0]]
        )
        self._get_cols_arr = np.array(
            [lay[F.ANGLE][0], lay[F.POSITION][0], lay[F.POSITION][0] + 1,
             lay[F.VELOCITY][0], lay[F.VELOCITY][0] + 1, lay[F.ANGULAR_VELOCITY][0]], dtype=np.intp
        )
        lay_set = _batch.get_body_layout(self._fields_set)
        self._set_stride = lay_set.float_stride
        # Columns of a set record holding vx, vy, omega (adjacent: step() writes them as one slice).
        self._set_cols = (lay_set[F.VELOCITY][0], lay_set[F.VELOCITY][0] + 1, lay_set[F.ANGULAR_VELOCITY][0])
        if self._set_cols != tuple(range(self._set_cols[0], self._set_cols[0] + 3)):  # pragma: no cover
            raise RuntimeError(f"unexpected pymunk batch layout {self._set_cols}")
        self._buf = _batch.Buffer()
        self._set_buf = _batch.Buffer()
        self._ids = np.zeros(0, dtype=np.uintp)  # body ids the record rows are mapped for (none yet)
        self._rows_body = np.zeros(0, dtype=np.intp)

    def _map_rows(self, ids: np.ndarray) -> None:
        """Rows of the batch records holding each robot body and each control body (by body id)."""
        row_of = {int(b): r for r, b in enumerate(ids)}
        body_rows = [row_of[b.id] for b in self._bodies]
        ctrl_rows = [row_of[c.id] for c in self._controls]
        self._rows_body = np.array(body_rows, dtype=np.intp)
        self._rows_ctrl = np.array(ctrl_rows, dtype=np.intp)
        # Bodies someone else added to the space keep their own velocities too.
        self._rows_other = np.setdiff1d(np.arange(len(ids)), body_rows + ctrl_rows)
        self._other_vel = np.zeros((self._rows_other.size, 3))
        self._records = np.zeros((len(ids), self._set_stride))
        self._set_buf.set_float_buf(self._records.reshape(-1))  # a view: step() writes records in place
        self._n_space_bodies = len(self.space.bodies)

    # ------------------------------------------------------------------ commands and stepping
    def set_commands(self, v_mps: np.ndarray, omega_radps: np.ndarray) -> None:
        """Set every robot's unicycle command (m/s, rad/s), shape (n,); applied from the next step on.

        Actuation noise (if configured) is drawn here, once per call, from each robot's own Generator,
        for robots whose command is not exactly (0, 0) (a stopped drive does not jitter); the result
        is then limited by :func:`limit_commands`.
        """
        v = np.asarray(v_mps, dtype=float).reshape(-1)
        w = np.asarray(omega_radps, dtype=float).reshape(-1)
        if v.shape != (self.n,) or w.shape != (self.n,):
            raise ValueError(f"commands must have shape ({self.n},), got {v.shape} and {w.shape}")
        if not self._noisy and world_compiled.within_limits(v, w, *self._limits):  # finite, nothing to limit
            self._v_cmd, self._w_cmd = v.copy(), w.copy()
            return
        if not math.isfinite(np.add.reduce(v) + np.add.reduce(w)):
            raise ValueError("commands must be finite")
        if self._noisy:
            z = self._draw_noise()
            moving = (v != 0) | (w != 0)
            v = v + moving * self._noise.linear_std_mps * z[:, 0]
            w = w + moving * self._noise.angular_std_radps * z[:, 1]
        self._v_cmd, self._w_cmd = _limit(v, w, *self._limits)

    def _draw_noise(self) -> np.ndarray:
        """(n, 2) standard normals, column 0 for v and 1 for omega; robot i's come from its own stream."""
        if self._noise_at >= self._noise_buf.shape[2]:
            self._noise_buf = np.stack([g.standard_normal((2, _NOISE_BLOCK)) for g in self._rngs])
            self._noise_at = 0
        z = self._noise_buf[:, :, self._noise_at]
        self._noise_at += 1
        return z

    def step(self) -> None:
        """Advance the world by exactly ``physics.dt_s`` seconds under the current commands."""
        v = self._v_cmd
        # pymunk moves bodies with the velocity solved in the previous step, so the velocity solved now
        # moves the robot during the next step: aim it at the heading half way through that step.
        if self._batch:
            if len(self.space.bodies) != self._n_space_bodies:  # someone added or removed a body:
                self._read_state()  # remap first, a short record buffer would be read past its end
            # Control bodies get the commands, robot bodies keep their own velocities (one compiled loop).
            world_compiled.write_commands(
                self._records, self._rows_ctrl, self._rows_body, self._set_cols[0], self._state, v, self._w_cmd,
                self._lead_s,
            )
            if self._rows_other.size:
                cx, cw = self._set_cols[0], self._set_cols[2]
                self._records[self._rows_other, cx : cw + 1] = self._other_vel
            _batch.set_space_bodies(self.space, self._fields_set, self._set_buf)  # _set_buf views rec
        else:
            mid = self._state[:, 0] + self._w_cmd * self._lead_s
            vx, vy = (v * np.cos(mid)).tolist(), (v * np.sin(mid)).tolist()
            for ctrl, a, b, om in zip(self._controls, vx, vy, self._w_cmd.tolist()):
                ctrl.velocity = (a, b)
                ctrl.angular_velocity = om
        self.space.step(self.dt_s)
        self.steps += 1
        self._read_state()

    def _read_state(self) -> None:
        """Cache (angle, x, y, vx, vy, omega) of every robot body as ``self._state`` (n, 6)."""
        if self._batch:
            buf = self._buf
            buf.clear()
            _batch.get_space_bodies(self.space, self._fields_get, buf)
            ids = np.frombuffer(buf.int_buf(), dtype=np.uintp)
            flat = np.frombuffer(buf.float_buf(), dtype=float).reshape(-1, self._get_stride)
            state = np.empty((self.n, 6))  # a new array each step: readers may keep the last one
            hvec = np.empty((self.n, 2))
            if not world_compiled.read_state(ids, self._ids, flat, self._rows_body, self._get_cols_arr, state, hvec):
                self._ids = ids.copy()  # bodies were added or removed: map the rows again
                self._map_rows(self._ids)
                world_compiled.read_state(ids, self._ids, flat, self._rows_body, self._get_cols_arr, state, hvec)
            if self._rows_other.size:
                self._other_vel = flat[self._rows_other][:, self._get_cols][:, 3:6]
        else:
            hvec = None
            state = np.array(
                [(b.angle, *b.position, *b.velocity, b.angular_velocity) for b in self._bodies], dtype=float
            ).reshape(self.n, 6)
        self._state = state
        self._pos = state[:, 1:3]
        self._vel = state[:, 3:5]
        self._omega = state[:, 5]
        self._theta = None  # derived on first read after each step
        self._hvec = hvec  # None: derived on first read

    # ------------------------------------------------------------------ reads (cached per step)
    def positions(self) -> np.ndarray:
        """(n, 2) body centres, metres."""
        return self._pos

    def headings(self) -> np.ndarray:
        """(n,) headings, radians in [-pi, pi), counter-clockwise from +x."""
        if self._theta is None:
            self._theta = (self._state[:, 0] + math.pi) % _TWO_PI - math.pi
        return self._theta

    def heading_vectors(self) -> np.ndarray:
        """(n, 2) unit heading vectors (cos, sin)."""
        if self._hvec is None:
            hvec = np.empty((self.n, 2))
            np.cos(self._state[:, 0], out=hvec[:, 0])
            np.sin(self._state[:, 0], out=hvec[:, 1])
            self._hvec = hvec
        return self._hvec

    def velocities(self) -> np.ndarray:
        """(n, 2) linear velocities of the body centres, m/s."""
        return self._vel

    def omegas(self) -> np.ndarray:
        """(n,) angular velocities, rad/s."""
        return self._omega

    def commanded(self) -> tuple[np.ndarray, np.ndarray]:
        """(v m/s, omega rad/s) each (n,): the commands in force after noise and limiting."""
        return self._v_cmd, self._w_cmd
