"""Compiled (numba) ToF geometry and reading: one call per sensor batch instead of dozens of numpy calls.

The arithmetic is that of the numpy backend of :mod:`syncsbc.sim.sensors`, operation for operation, so
the distances come out equal bit for bit: for sensor j at ``(ox, oy)`` with ray k of direction
``(ux, uy)`` and robot i at offset ``(dx, dy) = (px - ox, py - oy)``, ``cc = dx*dx + dy*dy - r*r``,
``b = dx*ux + dy*uy`` and the entry distance ``b - sqrt(b*b - cc)`` when it is >= 0 (else a miss); a
sensor inside a body (``cc < 0``) is blocked at 0. The ray directions themselves are an input (the numpy
backend's matrix product, whose rounding depends on BLAS): only what follows them is compiled.

What differs is which robots get tested. Every robot whose centre lies within one radius of the cone
(the sector of the rays, out to the nearest wall or the range) is; a robot outside it cannot stop a ray
before the cap, so it cannot change the reading. Swarms above ``GRID_MIN_ROBOTS`` find those robots in a
uniform grid of cells built once per call; smaller ones test every robot. Ties in distance go to the
lowest robot index.

Units: metres, radians. Arrays are float64 / intp, C-contiguous.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..core.cells import sort_into_cells

#: Swarms larger than this look candidates up in a grid of cells; smaller ones test every robot.
GRID_MIN_ROBOTS = 48
#: Slack, metres, added to every pruning test so that rounding can only keep a robot, never drop one.
_SLACK = 1e-9


@njit(cache=True, nogil=True)
def _wall(ox, oy, u, j, nrays, width, height):
    """Distance from sensor (ox, oy) to the arena wall along its nearest ray (column j of u), >= 0."""
    best = np.inf
    for k in range(nrays):
        ux = u[k, j]
        uy = u[nrays + k, j]
        if ux > 0:
            tx = (width * 1.0 - ox) / ux
        elif ux < 0:
            tx = (width * 0.0 - ox) / ux
        else:
            tx = np.inf
        if uy > 0:
            ty = (height * 1.0 - oy) / uy
        elif uy < 0:
            ty = (height * 0.0 - oy) / uy
        else:
            ty = np.inf
        t = tx if tx <= ty else ty
        if t < best:
            best = t
    return best if best >= 0.0 else 0.0


@njit(cache=True, nogil=True, inline="always")
def _entry(dx, dy, u, j, nrays, r2):
    """Nearest ray entry into the circle at offset (dx, dy): inf for a miss, 0 when the sensor is inside."""
    cc = dx * dx + dy * dy - r2
    if cc < 0:
        return 0.0
    best = np.inf
    for k in range(nrays):
        b = dx * u[k, j] + dy * u[nrays + k, j]
        t = b - math.sqrt(b * b - cc) if b * b - cc >= 0 else np.nan
        if t >= 0 and t < best:
            best = t
    return best


@njit(cache=True, nogil=True, inline="always")
def _consider(i, own, px, py, ox, oy, hx, hy, u, j, nrays, r, r2, reach, tan_half, lat0, near, who):
    """Test robot i against sensor j's rays; return the updated (near, who)."""
    if i == own:
        return near, who
    dx = px[i] - ox
    dy = py[i] - oy
    f = dx * hx + dy * hy
    if f < -r - _SLACK or f > reach:
        return near, who
    lat = abs(dx * hy - dy * hx)
    if lat > f * tan_half + lat0:
        return near, who
    t = _entry(dx, dy, u, j, nrays, r2)
    if t < near or (t == near and i < who):
        return t, i
    return near, who


@njit(cache=True, nogil=True)
def true_distances(idx, pos, head, u, nrays, radius, width, height, range_m, tan_half, cos_half, sin_half,
                   cell, dist, hit):
    """Noiseless reading of sensors ``idx`` into ``dist[idx]`` / ``hit[idx]`` (robot, or -1 for none).

    ``pos``, ``head`` (n, 2) are every robot's centre and unit heading; ``u`` (2 * nrays, m) holds the rays
    of sensor ``idx[j]`` in column j, x components first. ``cell`` > 0 builds a grid of that side.
    """
    px = pos[:, 0]
    py = pos[:, 1]
    hx = head[:, 0]
    hy = head[:, 1]
    n = px.size
    r = radius
    r2 = r * r
    lat0 = r / cos_half + _SLACK
    use_grid = cell > 0
    if use_grid:
        nx = max(1, int(math.ceil(width / cell)))
        ny = max(1, int(math.ceil(height / cell)))
        start, order, _ = sort_into_cells(px, py, cell, nx, ny)
    for j in range(idx.size):
        own = idx[j]
        sx, sy = hx[own], hy[own]
        ox = px[own] + r * sx
        oy = py[own] + r * sy
        wall = _wall(ox, oy, u, j, nrays, width, height)
        cap = wall if wall <= range_m else range_m
        reach = cap + r + _SLACK  # no ray enters a body centred farther ahead than this before the cap
        near = np.inf
        who = -1
        if use_grid:
            # Cells under the cone's bounding box (apex, both edges and the axis at `reach`), grown by r.
            ex1x, ex1y = reach * (sx * cos_half - sy * sin_half), reach * (sy * cos_half + sx * sin_half)
            ex2x, ex2y = reach * (sx * cos_half + sy * sin_half), reach * (sy * cos_half - sx * sin_half)
            grow = r + reach * (1.0 - cos_half) + 2 * _SLACK
            lox = min(0.0, ex1x, ex2x, reach * sx) - grow + ox
            hix = max(0.0, ex1x, ex2x, reach * sx) + grow + ox
            loy = min(0.0, ex1y, ex2y, reach * sy) - grow + oy
            hiy = max(0.0, ex1y, ex2y, reach * sy) + grow + oy
            c0 = min(max(int(math.floor(lox / cell)), 0), nx - 1)
            c1 = min(max(int(math.floor(hix / cell)), 0), nx - 1)
            r0 = min(max(int(math.floor(loy / cell)), 0), ny - 1)
            r1 = min(max(int(math.floor(hiy / cell)), 0), ny - 1)
            for cy in range(r0, r1 + 1):
                for c in range(cy * nx + c0, cy * nx + c1 + 1):
                    for q in range(start[c], start[c + 1]):
                        near, who = _consider(order[q], own, px, py, ox, oy, sx, sy, u, j, nrays, r, r2, reach,
                                              tan_half, lat0, near, who)
        else:
            for i in range(n):
                near, who = _consider(i, own, px, py, ox, oy, sx, sy, u, j, nrays, r, r2, reach, tan_half,
                                      lat0, near, who)
        if near < cap:
            dist[own] = near
            hit[own] = who
        else:
            dist[own] = cap
            hit[own] = -1


@njit(cache=True, nogil=True)
def readings(idx, dist, hit, gain_u, at, noisy, dropout_p, quantum_m, range_m, out_d, out_hit):
    """Noisy readings of sensors ``idx`` from their true ``dist`` / ``hit``, as the numpy backend's read.

    With ``noisy``, sample ``at[i]`` of ``gain_u`` (gain ``1 + noise_frac * z``, dropout uniform) is used
    for robot i and ``at[i]`` advances. Results go to ``out_d`` and ``out_hit`` (-1 where the reading is
    ``range_m``).
    """
    L = range_m
    for j in range(idx.size):
        i = idx[j]
        d = dist[i]
        u = 1.0
        if noisy:
            a = at[i]
            at[i] = a + 1
            v = d * gain_u[a, 0]
            u = gain_u[a, 1]
            if d >= L:
                v = L
            d = v if v >= 0.0 else 0.0
        if quantum_m > 0:
            d = np.rint(d / quantum_m) * quantum_m
        if d > L:
            d = L
        if dropout_p > 0 and u < dropout_p:
            d = L
        out_d[j] = d
        out_hit[j] = hit[i] if d < L else -1
