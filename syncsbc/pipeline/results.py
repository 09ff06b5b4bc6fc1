"""The on-board part's share of a run's result: its files and its summary blocks.

Everything is computed in :mod:`syncsbc.measure` from plain data (the journal's columns or their
tally, the robots' belief step functions, robots.csv's rows, the behavior segments); this module only gathers the inputs and puts
the blocks into the summary, in the order summary.json lists them.
"""

from __future__ import annotations

import numpy as np

from ..measure.groups import group_series, groups_block
from ..measure.messages import MessageTally, messages_block
from ..measure.summary import RobotFault
from ..measure.sync import sync_block
from ..scenario import Scenario
from ..sim.result import RunResult
from .onboard import Onboard


def add_onboard_results(
    result: RunResult, onboard: Onboard, scenario: Scenario, groups: tuple[np.ndarray, np.ndarray] | None = None,
    tally: MessageTally | None = None,
) -> None:
    """Add messages.csv, beliefs.csv and summary.json's ``protocol``, ``messages``, ``sync`` and
    ``groups`` blocks (and ``robot_faults`` when a robot crashed or restarted) to ``result``. ``groups``:
    (sample times s, group counts) counted while the run streamed its rows; else from ``result.robots``.
    ``tally``: the journal's rows counted while the run streamed them; else from the journal's columns."""
    journal, log, classes = onboard.medium.journal, onboard.log, onboard.classes
    n = onboard.n
    result.extra_files["messages.csv"] = journal.write_csv
    steps = log.close()
    result.extra_files["beliefs.csv"] = log.to_csv(classes).encode("utf-8") if log.keep else log.write_csv
    if tally is None:
        tally = MessageTally().add(journal.columns())
    else:
        journal.compact()  # the last rows reach the tally
    summary = result.summary
    summary.protocol = scenario.protocol.stack
    summary.messages = messages_block(tally, scenario.duration_s, n)
    send_t, kinds, nbytes, senders = journal.send_table()
    summary.sync = sync_block(
        steps, result.segments, classes, message_times=send_t, message_kinds=kinds, message_bytes=nbytes,
        message_senders=senders,
    )
    radius = scenario.network.radius_m
    g_times, g_counts = groups if groups is not None else group_series(result.robots, n, radius)
    summary.groups = groups_block(g_times, g_counts, radius, summary.sync.t_gt_s)
    if log.events:
        summary.robot_faults = [RobotFault(time_s=t, robot=r, event=e) for t, r, e in log.events]
