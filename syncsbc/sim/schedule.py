"""Which controller each robot runs, and when it moves on to the next step of its behavior schedule.

A schedule is a list of steps; a step ends at a simulated time (all robots together) or, per robot,
when that robot's own synchronized belief names a behavior (the ``on_sync`` hook, raised by the
protocol stack through :meth:`BehaviorSchedule.on_sync_belief`). Overrides pin chosen robots to a
halted state or to another controller from a given time on (anomaly scenarios).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..scenario.behavior import BehaviorConfig, ControllerRef, ControllerSpec
from .controllers import HALTED, BinaryController, known_controller


def resolve_controller(ref: ControllerRef) -> BinaryController:
    """A BinaryController from a known id or an inline spec."""
    if isinstance(ref, ControllerSpec):
        return BinaryController(
            ref.name, ref.v_f_mps, ref.omega_f_radps, ref.v_t_mps, ref.omega_t_radps, ref.behavior
        )
    return known_controller(ref)


@dataclass(frozen=True)
class Switch:
    """Robot ``robot`` entered schedule step ``step`` at ``time_s`` seconds."""

    time_s: float
    robot: int
    step: int


class BehaviorSchedule:
    """Per-robot schedule state. ``n`` robots; all start in step 0 at time 0."""

    def __init__(self, config: BehaviorConfig, n: int):
        self.config = config
        self.n = n
        self.steps = [resolve_controller(s.controller) for s in config.schedule]
        self.until = [s.until for s in config.schedule]
        self.step_of = np.zeros(n, dtype=int)
        self.entered_s = np.zeros(n)
        self.pending_s = np.full(n, np.inf)  # time a triggered on_sync switch takes effect
        self.switches: list[Switch] = [Switch(0.0, i, 0) for i in range(n)]
        self._gains_key: tuple | None = None
        self._gains = np.zeros((n, 4))
        # Per robot, (v, omega) for detected = False and True, picked by fancy indexing with the flag.
        self._v_by_flag = np.zeros((n, 2))
        self._w_by_flag = np.zeros((n, 2))
        self._overrides = [
            (ov.from_s, np.array(ov.robots, dtype=int), HALTED if ov.halted else resolve_controller(ov.controller))
            for ov in config.overrides
        ]

    # ------------------------------------------------------------------ time

    def advance(self, now_s: float) -> list[Switch]:
        """Apply every switch due by ``now_s`` (timed steps and pending on_sync switches)."""
        done: list[Switch] = []
        if len(self.steps) == 1:
            return done
        while True:
            moved = False
            for i in range(self.n):
                k = self.step_of[i]
                if k >= len(self.steps) - 1:
                    continue
                cond = self.until[k]
                due = cond.time_s + cond.delay_s if cond.time_s is not None else self.pending_s[i]
                if due <= now_s + 1e-12:
                    self._enter(i, k + 1, max(due, self.entered_s[i]), done)
                    moved = True
            if not moved:
                return done

    def _enter(self, robot: int, step: int, time_s: float, log: list[Switch]) -> None:
        self.step_of[robot] = step
        self.entered_s[robot] = time_s
        self.pending_s[robot] = np.inf
        sw = Switch(float(time_s), int(robot), int(step))
        self.switches.append(sw)
        log.append(sw)

    def on_sync_belief(self, robot: int, behavior: str | None, now_s: float) -> None:
        """The robot's synchronized belief now names ``behavior`` (None: no belief). Arms an on_sync switch."""
        k = self.step_of[robot]
        if behavior is None or k >= len(self.steps) - 1:
            return
        cond = self.until[k]
        if cond.on_sync is None or not np.isinf(self.pending_s[robot]):
            return
        wanted = self.steps[k].behavior if cond.on_sync == "own" else cond.on_sync
        if behavior == wanted:
            self.pending_s[robot] = now_s + cond.delay_s

    # ------------------------------------------------------------------ commands

    def controllers(self, now_s: float) -> list[BinaryController]:
        """The controller each robot runs at ``now_s`` (overrides win over the schedule)."""
        out = [self.steps[k] for k in self.step_of]
        for from_s, robots, ctrl in self._overrides:
            if now_s >= from_s:
                for r in robots:
                    out[r] = ctrl
        return out

    def gains(self, now_s: float) -> np.ndarray:
        """(N, 4) array of each robot's (V_f, a_f, V_t, a_t) at ``now_s``; cached until a switch or override starts."""
        key = (len(self.switches), sum(now_s >= f for f, _, _ in self._overrides) if self._overrides else 0)
        if key != self._gains_key:
            ctrls = self.controllers(now_s)
            self._gains = np.array([[c.v_f_mps, c.omega_f_radps, c.v_t_mps, c.omega_t_radps] for c in ctrls])
            self._v_by_flag = np.ascontiguousarray(self._gains[:, 0::2])
            self._w_by_flag = np.ascontiguousarray(self._gains[:, 1::2])
            self._gains_key = key
        return self._gains

    def commands(self, now_s: float, detected: np.ndarray, robots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(v m/s, omega rad/s) for ``robots`` given their ``detected`` flags."""
        self.gains(now_s)
        flag = np.asarray(detected, dtype=bool).view(np.uint8)  # 0 or 1: the column of each robot
        return self._v_by_flag[robots, flag], self._w_by_flag[robots, flag]

    def behavior_of_step(self, step: int) -> str | None:
        return self.steps[step].behavior
