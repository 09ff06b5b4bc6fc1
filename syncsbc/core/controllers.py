"""The known controllers as data: the authors' ``known_controllers`` table.

Nine binary controllers, C1-C3 cyclic pursuit, D1-D3 dispersal and A1-A3 aggregation, each given by
(V_f, a_f, V_t, a_t): linear speed in m/s and angular speed in rad/s when nothing is detected (f) and
when a robot is detected (t). The controllers that act on them are in ``syncsbc.sim.controllers``.
"""

from __future__ import annotations

from dataclasses import dataclass

from .classes import Behavior


@dataclass(frozen=True)
class ControllerParams:
    """One binary controller's parameters: speeds in m/s, turn rates in rad/s; ``behavior`` it produces."""

    name: str
    v_f_mps: float
    omega_f_radps: float
    v_t_mps: float
    omega_t_radps: float
    behavior: Behavior | None = None


#: Known controllers by id, in the table's order.
KNOWN_CONTROLLERS: dict[str, ControllerParams] = {
    c.name: c
    for c in (
        ControllerParams("C1", 0.05, -1.385, 0.08889333, 1.506, "cyclic_pursuit"),
        ControllerParams("C2", 0.05012667, 1.4, 0.07196667, -0.4, "cyclic_pursuit"),
        ControllerParams("C3", 0.05, -1.026, 0.05, 0.585, "cyclic_pursuit"),
        ControllerParams("D1", 0.05364333, -1.026, -0.05929333, -0.48, "dispersal"),
        ControllerParams("D2", 0.05556667, -1.392, -0.06078333, -0.61, "dispersal"),
        ControllerParams("D3", -0.05196667, -1.548, -0.08466667, -0.561, "dispersal"),
        ControllerParams("A1", -0.08636667, -0.86, 0.05, -1.567, "aggregation"),
        ControllerParams("A2", -0.08073667, -0.475, -0.05945667, -0.889, "aggregation"),
        ControllerParams("A3", -0.09, 0.4, 0.07393, 0.4, "aggregation"),
    )
}


def known_id(name: str) -> str | None:
    """The table id ``name`` spells (case and surrounding blanks ignored), or None if it names none."""
    key = name.strip().upper()
    return key if key in KNOWN_CONTROLLERS else None
