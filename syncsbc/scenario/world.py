"""Scenario sections for the physical world: arena, robots, placement, physics, sensor."""

from __future__ import annotations

import math
from typing import Annotated, Literal, Union

from pydantic import Field, model_validator

from ..core.geometry import GridLayout, grid_layout, inside, scaled_arena_m
from .base import Section
from .overlap import first_overlap

#: Default arena (metres) used with 8 robots in the lab's simulator.
DEFAULT_ARENA_W_M = 1.71
DEFAULT_ARENA_H_M = 1.42
DEFAULT_ROBOTS = 8


class ArenaConfig(Section):
    width_m: float = Field(DEFAULT_ARENA_W_M, gt=0, description="Arena width along x, metres.")
    height_m: float = Field(DEFAULT_ARENA_H_M, gt=0, description="Arena height along y, metres.")
    scale_with_robots: bool = Field(
        False,
        description=(
            "Keep the area per robot of the default (1.71 m x 1.42 m for 8 robots) for other swarm "
            "sizes: both sides are scaled by sqrt(count / 8), keeping the aspect ratio."
        ),
    )
    wall_thickness_m: float = Field(0.01, gt=0, description="Wall segment radius, metres.")

    def size_for(self, count: int) -> tuple[float, float]:
        """Effective (width_m, height_m) for a swarm of ``count`` robots."""
        if not self.scale_with_robots:
            return self.width_m, self.height_m
        return scaled_arena_m(self.width_m, self.height_m, count, DEFAULT_ROBOTS)


class GridPlacement(Section):
    kind: Literal["grid"] = "grid"
    dx_m: float = Field(0.38, gt=0, description="Spacing between columns, metres (authors: 0.38).")
    dy_m: float = Field(0.7, gt=0, description="Spacing between rows, metres (authors: 0.7).")
    columns: int | None = Field(
        None,
        ge=1,
        description=(
            "Robots per row; default: a balanced grid, ceil(sqrt(count * dy_m / dx_m)) (4 x 2 for 8 robots, "
            "the authors' layout), capped at as many as fit the arena width."
        ),
    )
    heading: Literal["random", "zero"] = Field(
        "random", description="Initial headings: uniform random (seeded) or all 0 rad."
    )

    def layout(self, count: int, width_m: float, radius_m: float) -> GridLayout:
        """The grid of ``count`` robots in an arena ``width_m`` wide (columns: see ``columns``)."""
        return grid_layout(count, width_m, radius_m, self.dx_m, self.dy_m, self.columns)


class RandomPlacement(Section):
    kind: Literal["random"] = "random"
    clearance_m: float = Field(0.01, ge=0, description="Extra gap kept between robots and to walls, metres.")
    max_tries: int = Field(10000, ge=1, description="Rejection-sampling attempts per robot before giving up.")


class Pose(Section):
    x_m: float
    y_m: float
    theta_rad: float = 0.0


class ExplicitPlacement(Section):
    kind: Literal["explicit"] = "explicit"
    poses: list[Pose] = Field(
        default_factory=list,
        description="One pose per robot, metres and radians, origin at the arena's lower-left corner.",
    )


Placement = Annotated[Union[GridPlacement, RandomPlacement, ExplicitPlacement], Field(discriminator="kind")]


class ActuationNoise(Section):
    linear_std_mps: float = Field(0.0, ge=0, description="Std of Gaussian noise on commanded v, m/s.")
    angular_std_radps: float = Field(0.0, ge=0, description="Std of Gaussian noise on commanded omega, rad/s.")


class RobotsConfig(Section):
    count: int = Field(DEFAULT_ROBOTS, ge=1, le=100000, description="Number of robots.")
    radius_m: float = Field(0.058, gt=0, description="Body radius, metres (HeRo+ URDF 0.0582).")
    mass_kg: float = Field(0.85, gt=0, description="Body mass, kg.")
    wheel_radius_m: float = Field(0.0255, gt=0, description="Wheel radius, metres.")
    wheel_track_m: float = Field(0.059, gt=0, description="Distance between the wheels, metres.")
    max_speed_mps: float = Field(0.20, gt=0, description="Linear speed limit, m/s (HeRo firmware).")
    max_omega_radps: float = Field(8.0, gt=0, description="Angular speed limit, rad/s (HeRo firmware).")
    max_force_n: float = Field(
        2.0, gt=0, description="Largest force the drive can apply to push against contacts, newtons."
    )
    max_torque_nm: float = Field(0.05, gt=0, description="Largest drive torque, newton-metres.")
    placement: Placement = Field(default_factory=GridPlacement)
    actuation_noise: ActuationNoise = Field(default_factory=ActuationNoise)

    @model_validator(mode="after")
    def _explicit_count(self) -> "RobotsConfig":
        if isinstance(self.placement, ExplicitPlacement) and len(self.placement.poses) != self.count:
            raise ValueError(
                f"explicit placement lists {len(self.placement.poses)} poses for {self.count} robots"
            )
        return self


class PhysicsConfig(Section):
    dt_s: float = Field(0.02, gt=0, le=1.0, description="Physics tick, seconds.")
    iterations: int = Field(10, ge=1, description="pymunk solver iterations per step.")


class SensorConfig(Section):
    rays: int = Field(5, ge=1, le=64, description="Rays in the time-of-flight cone.")
    fov_deg: float = Field(25.0, ge=0, lt=180, description="Full cone angle, degrees (VL53L0X ~25).")
    range_m: float = Field(2.0, gt=0, description="Maximum range, metres; beyond it the reading is range_m.")
    rate_hz: float = Field(22.0, gt=0, description="Sample rate, Hz (HeRo+ ~22).")
    noise_frac: float = Field(
        0.01, ge=0, description="Gaussian noise std as a fraction of the true distance (dimensionless)."
    )
    dropout_p: float = Field(
        0.0, ge=0, le=1, description="Probability a sample is lost; a lost sample reads range_m."
    )
    quantum_m: float = Field(0.001, ge=0, description="Quantisation step, metres (0 = none).")


def check_placement(arena: ArenaConfig, robots: RobotsConfig) -> None:
    """Raise ValueError when the robots cannot be placed in the arena as configured."""
    w, h = arena.size_for(robots.count)
    r = robots.radius_m
    p = robots.placement
    if 2 * r >= min(w, h):
        raise ValueError(f"robots.radius_m: robots of radius {r} m do not fit an arena of {w:.3f} m x {h:.3f} m")
    if isinstance(p, ExplicitPlacement):
        for i, pose in enumerate(p.poses):
            if not inside(pose.x_m, pose.y_m, w, h, r):
                raise ValueError(
                    f"robots.placement.poses.{i}: ({pose.x_m}, {pose.y_m}) is not inside the "
                    f"{w:.3f} m x {h:.3f} m arena with the body radius {r} m"
                )
        pair = first_overlap([(pose.x_m, pose.y_m) for pose in p.poses], r)
        if pair is not None:
            raise ValueError(f"robots.placement.poses: robots {pair[0]} and {pair[1]} overlap")
    elif isinstance(p, GridPlacement):
        grid = p.layout(robots.count, w, r)
        if grid.overlaps(r):
            raise ValueError(f"robots.placement: grid spacing is smaller than a robot's diameter ({2 * r} m): robots would overlap")
        if not grid.fits(w, h, r):
            need_w, need_h = grid.extent_m(r)
            raise ValueError(
                f"robots.placement: a grid of {robots.count} robots ({grid.columns} per row, {grid.rows} rows) needs "
                f"{need_w:.3f} m x {need_h:.3f} m but the arena is {w:.3f} m x {h:.3f} m"
            )
    else:  # random
        disc = math.pi * (r + p.clearance_m) ** 2 * robots.count
        if disc > 0.5 * w * h:
            raise ValueError(
                f"robots.placement: {robots.count} robots cover {disc / (w * h):.0%} of the arena; random placement needs at most 50%"
            )
