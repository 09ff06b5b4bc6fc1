"""Each live robot's record of its run: one JSON array per line, appended and flushed as it happens.

A robot process writes its own file (``robot-<i>.jsonl``), and a restarted process appends to it, so
a SIGKILL loses nothing the robot had done. Records (times are run seconds unless named local):

    ["boot", t, incarnation, keep_state, restored]   the process started (restored: events in the state it reloaded, or null)
    ["send", t, incarnation, seq, kind, bytes, [j...]]  a broadcast and the robots in range
    ["drop", t, incarnation, seq, reason, [j...]]    copies stopped at send time (loss, partition, blackout)
    ["tx", t, incarnation, seq, [j...], dup]         copies handed to UDP (after the drawn latency)
    ["recv", t, sender, incarnation, seq, dup]       a copy received and delivered to the protocol
    ["rdrop", t, sender, incarnation, seq, reason, dup]  a copy received but dropped (blackout, out_of_range, crashed)
    ["ghost", t, sender, incarnation, seq, dup]      a candidate out of range at delivery (range_check: delivery): never a receiver
    ["view", t, P, I, b, s, anomaly]                 beliefs.csv's row
    ["ev", local_t, kind, payload, outcome]          an event the protocol handled; outcome: its belief changes and broadcasts
    ["crash", t] / ["restart", t, keep_state]        (asyncio mode) the robot went down / came back
    ["fail", t, text]                                the robot stopped on an error
    ["end", t]                                       the robot stopped at the end of the run
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Iterator


class RobotLog:
    """Appends records to ``path``; when ``durable``, every record reaches the OS before ``write`` returns
    (a process that may be SIGKILLed); otherwise records are buffered until ``close``."""

    def __init__(self, path: str | Path, durable: bool = True):
        self.path = Path(path)
        self.durable = durable
        self._fh = self.path.open("a", encoding="utf-8")
        self._dumps = json.JSONEncoder(separators=(",", ":")).encode

    def write(self, *record: Any) -> None:
        self._fh.write(self._dumps(record) + "\n")
        if self.durable:
            self._fh.flush()

    def close(self) -> None:
        self._fh.close()


def read_log(path: str | Path) -> Iterator[list]:
    """The records of a robot's file; a last line cut short by a kill is skipped."""
    p = Path(path)
    if not p.is_file():
        return
    with p.open(encoding="utf-8") as fh:
        for line in fh:
            if not line.endswith("\n"):
                break
            yield json.loads(line)


def log_path(work_dir: str | Path, robot: int) -> Path:
    return Path(work_dir) / f"robot-{robot}.jsonl"
