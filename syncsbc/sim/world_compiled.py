"""Compiled (numba) transfers between the world's arrays and pymunk's batch records, one call each way.

:class:`syncsbc.sim.world.World` writes every tick's commands into the records that
``pymunk.batch.set_space_bodies`` reads, and reads the robots' state back from the records that
``get_space_bodies`` fills. Done with numpy these are a dozen small calls per tick; here each is one loop
with the same arithmetic, so the numbers are the same bit for bit (``math.cos`` / ``math.sin`` are the
C library's, as numpy's float64 cos and sin are; tests/test_world.py checks it).

Units: metres, seconds, radians.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, nogil=True)
def write_commands(rec, rows_ctrl, rows_body, col, state, v, w, lead_s):
    """Fill the velocity columns ``col``, ``col + 1``, ``col + 2`` (vx, vy, omega) of the set records.

    Robot i's control body (record ``rows_ctrl[i]``) gets speed ``v[i]`` along the heading
    ``state[i, 0] + w[i] * lead_s`` and turn rate ``w[i]``; its body (record ``rows_body[i]``) keeps its
    own velocity ``state[i, 3:6]``.
    """
    for i in range(rows_ctrl.size):
        mid = state[i, 0] + w[i] * lead_s
        r = rows_ctrl[i]
        rec[r, col] = v[i] * math.cos(mid)
        rec[r, col + 1] = v[i] * math.sin(mid)
        rec[r, col + 2] = w[i]
        b = rows_body[i]
        rec[b, col] = state[i, 3]
        rec[b, col + 1] = state[i, 4]
        rec[b, col + 2] = state[i, 5]


@njit(cache=True, nogil=True)
def read_state(ids, known, flat, rows_body, cols, state, head):
    """Robot i's (angle, x, y, vx, vy, omega) from record ``rows_body[i]`` of the get records ``flat``
    (columns ``cols``) into ``state[i]``, and its unit heading (cos, sin of the angle) into ``head[i]``.

    Returns False, reading nothing, unless the records' body ``ids`` are the ``known`` ones the rows were
    mapped for (in the same order): someone added or removed a body, and the rows must be mapped again.
    """
    if ids.size != known.size:
        return False
    for k in range(ids.size):
        if ids[k] != known[k]:
            return False
    for i in range(rows_body.size):
        r = rows_body[i]
        for c in range(6):
            state[i, c] = flat[r, cols[c]]
        head[i, 0] = math.cos(state[i, 0])
        head[i, 1] = math.sin(state[i, 0])
    return True


@njit(cache=True, nogil=True)
def within_limits(v, w, vmax, wmax, half_track):
    """Whether every command is finite and within both drive limits (as ``world._within_limits``)."""
    for i in range(v.size):
        aw = abs(w[i])
        if not (abs(v[i]) + aw * half_track <= vmax and aw <= wmax):  # NaN fails both comparisons
            return False
    return True
