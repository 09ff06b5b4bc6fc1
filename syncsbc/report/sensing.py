"""What figures need from a run's ToF stream: when each robot first read its sensor.

robots.csv carries the sensor's range (2 m) in ``tof_m`` before a robot's first reading; a figure that
draws rays from it must not draw those placeholders.
"""

from __future__ import annotations

import numpy as np

from .rundir import RunDir


def first_tof_times(run: RunDir, robots: np.ndarray) -> np.ndarray:
    """Per robot (ids ``robots``), the time of its first ToF reading, seconds: from tof.npz when the run has
    it (inf for a robot that never read), else just after the first robots.csv sample."""
    p = run.path / "tof.npz"
    if p.is_file():
        out = np.full(len(robots), np.inf)
        try:
            with np.load(p) as z:
                for j, r in enumerate(robots):
                    key = f"time_s_{int(r)}"
                    if key in z.files and len(z[key]):
                        out[j] = float(z[key][0])
            return out
        except (OSError, ValueError):
            pass
    t = run.robots.time_s
    return np.full(len(robots), (float(t[0]) if len(t) else 0.0) + 1e-9)
