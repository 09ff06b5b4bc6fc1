"""Collects what a run produces while it runs: metric samples, robot rows, ToF streams, segments."""

from __future__ import annotations

import math

import numpy as np

from ..measure.convergence import segments_converged_mask
from ..measure.metrics import METRIC_NAMES
from ..measure.summary import SegmentBlock, Summary, Switch
from ..scenario import Scenario
from .result import RunResult, Segment


class _Cadence:
    """Sampling at a fixed period, checked at tick boundaries: due at the first tick at or after each sample time."""

    def __init__(self, period_s: float):
        self.period_s = period_s
        self.next_s = 0.0

    def due(self, now: float) -> bool:
        if now + 1e-9 < self.next_s:
            return False
        missed = max(0, math.floor((now - self.next_s) / self.period_s + 1e-9))
        self.next_s += self.period_s * (missed + 1)
        return True


class Recorder:
    """Append-only buffers, sampled at the tick boundaries the kernel passes in."""

    def __init__(self, scenario: Scenario, n: int):
        self.scenario = scenario
        self.n = n
        self._metrics_clock = _Cadence(1.0 / scenario.metrics.rate_hz)
        self._robots_clock = _Cadence(1.0 / scenario.output.robots_rate_hz)
        self._metric_rows: list[list[float]] = []
        self._robot_blocks: list[np.ndarray] = []
        # Every batch of ToF reads as (robots, times_s, tof_m) copies; split per robot in result().
        self._tof_batches: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self.segments: list[Segment] = []
        #: Where robot rows and ToF reads go instead of these buffers (``robots(block)``, ``tof(robots,
        #: times, d)``; a run-directory stream, see syncsbc.pipeline.stream), or None to keep them here.
        self.sink = None

    # ------------------------------------------------------------------ due checks (tick granularity)

    def metrics_due(self, now: float) -> bool:
        return self._metrics_clock.due(now)

    def robots_due(self, now: float) -> bool:
        return self._robots_clock.due(now)

    # ------------------------------------------------------------------ records

    def metrics(self, now: float, values: dict[str, float]) -> None:
        self._metric_rows.append([now, *(values[k] for k in METRIC_NAMES)])

    def robots(self, now, pos, theta, v, w, tof, detected) -> None:
        block = np.empty((self.n, 9))
        block[:, 0] = now
        block[:, 1] = np.arange(self.n)
        block[:, 2:4] = pos
        block[:, 4] = theta
        block[:, 5] = v
        block[:, 6] = w
        block[:, 7] = tof
        block[:, 8] = detected
        if self.sink is not None:
            self.sink.robots(block)
        else:
            self._robot_blocks.append(block)

    def tof(self, robots: np.ndarray, times: np.ndarray, d: np.ndarray) -> None:
        if self.sink is not None:
            self.sink.tof(robots, times, d)
        else:
            self._tof_batches.append((robots.copy(), times.copy(), d.copy()))

    def _tof_streams(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per robot, (times_s, tof_m) of its reads in the order they were recorded."""
        if not self._tof_batches:
            return [(np.zeros(0), np.zeros(0)) for _ in range(self.n)]
        robots, times, d = (np.concatenate(parts) for parts in zip(*self._tof_batches))
        order = np.argsort(robots, kind="stable")  # by robot, keeping each robot's reads in order
        ends = np.cumsum(np.bincount(robots, minlength=self.n))[:-1]
        return list(zip(np.split(times[order].astype(float, copy=False), ends), np.split(d[order].astype(float, copy=False), ends)))

    def start_segment(self, now: float, step: int, schedule) -> None:
        ctrl = schedule.steps[step]
        self.segments.append(Segment(behavior=ctrl.behavior, controller=ctrl.name, step=step, start_s=now))

    def end_segment(self, now: float, detector) -> None:
        seg = self.segments[-1]
        seg.end_s = now
        seg.t_gt_s = None if detector is None else detector.t_gt_s

    # ------------------------------------------------------------------ result

    def result(self, *, wall_time_s: float, world, bands, switches) -> RunResult:
        sc = self.scenario
        samples = np.array(self._metric_rows, dtype=float).reshape(-1, 1 + len(METRIC_NAMES))
        # t_GT is established online hold_s late; the column marks every sample from each segment's t_GT on.
        converged = segments_converged_mask(samples[:, 0], [s.as_dict() for s in self.segments])
        metrics = np.column_stack([samples, converged])
        robots = np.concatenate(self._robot_blocks) if self._robot_blocks else np.empty((0, 9))
        tof = self._tof_streams()
        first = self.segments[0]
        summary = Summary(
            name=sc.name,
            seed=sc.seed,
            robots=self.n,
            duration_s=sc.duration_s,
            wall_time_s=round(wall_time_s, 6),
            real_time_factor=round(sc.duration_s / wall_time_s, 3) if wall_time_s > 0 else None,
            behavior=first.behavior,
            controller=first.controller,
            t_gt_s=first.t_gt_s,
            arena_w_m=world.width_m,
            arena_h_m=world.height_m,
            segments=[SegmentBlock(**s.as_dict()) for s in self.segments],
            switches=[
                Switch(time_s=float(s.time_s), robot=int(s.robot), step=int(s.step))
                for s in switches
                if s.time_s > 0 or s.step > 0
            ],
        )
        return RunResult(scenario=sc, summary=summary, metrics=metrics, robots=robots, tof=tof, segments=list(self.segments))
