"""The columns of every CSV file of a run directory, declared once for the writers and the readers
(formats and units: docs/results.md).

Each ``*_COLUMNS`` is the header a run writes, in order. Each ``*_REQUIRED`` is what a reader needs
to find (in any order) in a file, which may come from another simulator: ``report.rundir`` reads
``metrics.csv`` without ``converged``, and ``messages.csv`` and ``beliefs.csv`` with their time column
named either of ``TIME_COLUMNS`` and only the ``*_REQUIRED`` columns beyond it.
"""

from __future__ import annotations

#: The swarm metrics, in the column order of metrics.csv (definitions and units: syncsbc.measure.metrics).
METRIC_NAMES: tuple[str, ...] = ("scatter", "radial_variance", "average_speed", "angular_momentum", "group_rotation")

#: metrics.csv: time (s), the metrics, and converged (0/1: within the behavior's band, held).
METRICS_COLUMNS: tuple[str, ...] = ("time_s", *METRIC_NAMES, "converged")
METRICS_REQUIRED: tuple[str, ...] = ("time_s", *METRIC_NAMES)

#: robots.csv: time (s), robot index, pose (m, m, rad), applied velocity (m/s, rad/s), ToF reading (m), detected (0/1).
ROBOTS_COLUMNS: tuple[str, ...] = ("time_s", "robot", "x_m", "y_m", "theta_rad", "v_mps", "omega_radps", "tof_m", "detected")
ROBOTS_REQUIRED: tuple[str, ...] = ROBOTS_COLUMNS

#: messages.csv (the message journal): event time (s), event, message id, kind, sender, receiver,
#: size (bytes), latency (s), drop reason, duplicate (0/1).
MESSAGES_COLUMNS: tuple[str, ...] = (
    "time_s", "event", "msg_id", "kind", "sender", "receiver", "bytes", "latency_s", "reason", "duplicate",
)
#: messages.csv as written before its time column was named like every other file's (readers accept it).
MESSAGES_COLUMNS_T_S: tuple[str, ...] = ("t_s", *MESSAGES_COLUMNS[1:])
MESSAGES_REQUIRED: tuple[str, ...] = ("event",)  #: besides the time column

#: beliefs.csv: the per-robot vector fields, one column per class each (``P_aggregation``, ...).
BELIEF_VECTORS: tuple[str, ...] = ("P", "I", "b", "s")
#: beliefs.csv's key columns: time (s) and robot; a row's other columns are that robot's fields.
BELIEFS_KEYS: tuple[str, ...] = ("time_s", "robot")
BELIEFS_REQUIRED: tuple[str, ...] = ("robot",)  #: besides the time column

#: Names a reader accepts for the time column of messages.csv and beliefs.csv, seconds (files written before
#: messages.csv's column was renamed time_s call it t_s).
TIME_COLUMNS: tuple[str, ...] = ("time_s", "t_s")


def belief_columns(classes: tuple[str, ...]) -> list[str]:
    """beliefs.csv's header: time (s), robot, then P, I (probabilities), b, s (0/1) per class, anomaly (0 to 1)."""
    cols = list(BELIEFS_KEYS)
    for prefix in BELIEF_VECTORS:
        cols += [f"{prefix}_{c}" for c in classes]
    return cols + ["anomaly"]
