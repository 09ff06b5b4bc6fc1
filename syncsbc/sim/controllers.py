"""Binary swarm controllers: a (v, omega) command chosen by whether the ToF sensor detects a robot.

The nine known controllers' parameters (C1-C3 cyclic pursuit, D1-D3 dispersal, A1-A3 aggregation) are
the table in :mod:`syncsbc.core.controllers`; :func:`known_controller` gives the controller for an id.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.controllers import KNOWN_CONTROLLERS, ControllerParams, known_id


@dataclass(frozen=True)
class BinaryController(ControllerParams):
    """A controller acting on its parameters: (V_f, a_f) when nothing is detected, (V_t, a_t) when a robot is."""

    def command(self, detected: np.ndarray | bool) -> tuple[np.ndarray, np.ndarray]:
        """(v m/s, omega rad/s) for each element of ``detected``."""
        d = np.asarray(detected, dtype=bool)
        v = np.where(d, self.v_t_mps, self.v_f_mps)
        w = np.where(d, self.omega_t_radps, self.omega_f_radps)
        return v, w


HALTED = BinaryController("halted", 0.0, 0.0, 0.0, 0.0, None)

_KNOWN: dict[str, BinaryController] = {
    name: BinaryController(p.name, p.v_f_mps, p.omega_f_radps, p.v_t_mps, p.omega_t_radps, p.behavior)
    for name, p in KNOWN_CONTROLLERS.items()
}


def known_controller(name: str) -> BinaryController:
    """Look up a known controller by id (case-insensitive); KeyError names the valid ids."""
    key = known_id(name)
    if key is None:
        raise KeyError(f"unknown controller {name!r}; known: {', '.join(KNOWN_CONTROLLERS)}")
    return _KNOWN[key]
