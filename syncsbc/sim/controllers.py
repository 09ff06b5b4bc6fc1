"""Binary swarm controllers: a (v, omega) command chosen by whether the ToF sensor detects a robot.

The nine known controllers (C1-C3 cyclic pursuit, D1-D3 dispersal, A1-A3 aggregation) are the
authors' ``known_controllers`` table. Values are (V_f, a_f, V_t, a_t): linear m/s and angular rad/s
when nothing is detected (f) and when a robot is detected (t).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BinaryController:
    name: str
    v_f_mps: float
    omega_f_radps: float
    v_t_mps: float
    omega_t_radps: float
    behavior: str | None = None

    def command(self, detected: np.ndarray | bool) -> tuple[np.ndarray, np.ndarray]:
        """(v m/s, omega rad/s) for each element of ``detected``."""
        d = np.asarray(detected, dtype=bool)
        v = np.where(d, self.v_t_mps, self.v_f_mps)
        w = np.where(d, self.omega_t_radps, self.omega_f_radps)
        return v, w


HALTED = BinaryController("halted", 0.0, 0.0, 0.0, 0.0, None)

KNOWN_CONTROLLERS: dict[str, BinaryController] = {
    c.name: c
    for c in (
        BinaryController("C1", 0.05, -1.385, 0.08889333, 1.506, "cyclic_pursuit"),
        BinaryController("C2", 0.05012667, 1.4, 0.07196667, -0.4, "cyclic_pursuit"),
        BinaryController("C3", 0.05, -1.026, 0.05, 0.585, "cyclic_pursuit"),
        BinaryController("D1", 0.05364333, -1.026, -0.05929333, -0.48, "dispersal"),
        BinaryController("D2", 0.05556667, -1.392, -0.06078333, -0.61, "dispersal"),
        BinaryController("D3", -0.05196667, -1.548, -0.08466667, -0.561, "dispersal"),
        BinaryController("A1", -0.08636667, -0.86, 0.05, -1.567, "aggregation"),
        BinaryController("A2", -0.08073667, -0.475, -0.05945667, -0.889, "aggregation"),
        BinaryController("A3", -0.09, 0.4, 0.07393, 0.4, "aggregation"),
    )
}


def known_controller(name: str) -> BinaryController:
    """Look up a known controller by id (case-insensitive); KeyError names the valid ids."""
    key = name.strip().upper()
    if key not in KNOWN_CONTROLLERS:
        raise KeyError(f"unknown controller {name!r}; known: {', '.join(KNOWN_CONTROLLERS)}")
    return KNOWN_CONTROLLERS[key]
