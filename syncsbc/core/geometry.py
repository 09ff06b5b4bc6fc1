"""Plane geometry that validation and simulation must agree on: the arena's size for a swarm, the
grid layout of the initial placement, and angle wrapping. Lengths in metres, angles in radians;
origin at the arena's lower-left corner, x along the width.

``syncsbc.scenario.world`` checks a placement with these functions and ``syncsbc.sim.placement``
places robots with the same ones, so a grid the checker accepts is the grid that is placed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Slack when comparing a grid's extent with the arena, metres (rounding of the spacings' sums).
FIT_TOLERANCE_M = 1e-9


def scaled_arena_m(width_m: float, height_m: float, count: int, reference_count: int) -> tuple[float, float]:
    """(width_m, height_m) scaled by sqrt(count / reference_count): the area per robot kept, the aspect too."""
    k = math.sqrt(count / reference_count)
    return width_m * k, height_m * k


def grid_columns(count: int, width_m: float, radius_m: float, dx_m: float, dy_m: float, columns: int | None = None) -> int:
    """Robots per grid row: ``columns`` when given, else a balanced grid, ceil(sqrt(count dy / dx)),
    capped at as many columns as fit ``width_m`` with bodies of ``radius_m`` (and at ``count``)."""
    if columns is not None:
        return columns
    fit = max(1, int((width_m - 2 * radius_m) // dx_m) + 1)
    balanced = math.ceil(math.sqrt(count * dy_m / dx_m))
    return max(1, min(fit, balanced, count))


@dataclass(frozen=True)
class GridLayout:
    """``count`` robots in rows of ``columns``, ``dx_m`` apart along x and ``dy_m`` along y, row-major
    from the bottom left; a partly filled last row starts at the left column."""

    count: int
    columns: int
    dx_m: float
    dy_m: float

    @property
    def rows(self) -> int:
        return math.ceil(self.count / self.columns)

    def span_m(self) -> tuple[float, float]:
        """Distance between the outermost centres along x and y, metres."""
        return (min(self.columns, self.count) - 1) * self.dx_m, (self.rows - 1) * self.dy_m

    def extent_m(self, radius_m: float) -> tuple[float, float]:
        """The block the bodies cover (centre span plus a diameter), metres."""
        sx, sy = self.span_m()
        return sx + 2 * radius_m, sy + 2 * radius_m

    def overlaps(self, radius_m: float) -> bool:
        """Whether neighbouring bodies of ``radius_m`` would overlap (a spacing below a diameter)."""
        return self.dx_m < 2 * radius_m or (self.rows > 1 and self.dy_m < 2 * radius_m)

    def fits(self, width_m: float, height_m: float, radius_m: float) -> bool:
        """Whether the block fits a ``width_m`` x ``height_m`` arena."""
        w, h = self.extent_m(radius_m)
        return w <= width_m + FIT_TOLERANCE_M and h <= height_m + FIT_TOLERANCE_M

    def centres(self, width_m: float, height_m: float) -> np.ndarray:
        """(count, 2) centres, metres, the whole block centred in the arena."""
        span_x, span_y = self.span_m()
        i = np.arange(self.count)
        x = (width_m - span_x) / 2 + (i % self.columns) * self.dx_m
        y = (height_m - span_y) / 2 + (i // self.columns) * self.dy_m
        return np.column_stack([x, y])


def grid_layout(
    count: int, width_m: float, radius_m: float, dx_m: float, dy_m: float, columns: int | None = None
) -> GridLayout:
    """The layout of ``count`` robots in an arena ``width_m`` wide (columns by :func:`grid_columns`)."""
    return GridLayout(count, grid_columns(count, width_m, radius_m, dx_m, dy_m, columns), dx_m, dy_m)


def inside(x_m: float, y_m: float, width_m: float, height_m: float, radius_m: float) -> bool:
    """Whether a body of ``radius_m`` centred at (x_m, y_m) lies inside the arena."""
    return radius_m <= x_m <= width_m - radius_m and radius_m <= y_m <= height_m - radius_m


def wrap_angle(theta: np.ndarray) -> np.ndarray:
    """Angles in radians wrapped to [-pi, pi)."""
    return (np.asarray(theta, dtype=float) + math.pi) % (2 * math.pi) - math.pi
