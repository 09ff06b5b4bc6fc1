"""One live robot's radio: the simulator's radio models applied around a real UDP socket.

Sending (``broadcast``), at the send instant: the receivers are the robots within the sender's
transmit radius at the positions of the trace (plus ``delivery_margin_m`` under ``range_check:
delivery``); then, as in ``syncsbc.net.medium``, the sender's radio blackout, the partitions of the
fault timeline (``net/faults.py``) and the loss model (``net/models.py``) stop copies, each named in the
robot's log; the latency model draws the delay (per transmission or per copy, FIFO per link when the
scenario says so) and each surviving copy is handed to the socket after that delay, a duplicated copy
(``duplicate_p``) after its own. Receiving (``receive``): a copy arriving while the robot is down, its
radio blacked out, or (``range_check: both``) out of range is dropped with that reason; every other
copy reaches the protocol.

Random draws come from the same models and stream names as the simulator's, made per sender
(``RobotStreams``): the same scenario and seed draw the same numbers in every live run, but not the
simulator's (there, all senders share one stream in global send order).

Not modelled live: transmit queues and collisions (``network.capacity``) and occlusion; live mode
refuses scenarios that ask for them (:func:`unsupported`).
"""

from __future__ import annotations

import math
import socket
from typing import Callable

import numpy as np

from ..core.rng import RandomStreams
from ..net.draws import Draws
from ..net.faults import FaultTimeline
from ..net.models import latency_model, loss_model
from ..scenario.network import NetworkConfig
from .codec import Envelope, encode
from .log import RobotLog
from .trace import PositionTrace


class RobotStreams:
    """``RandomStreams`` of one sender: every named stream is also indexed by the robot (link seeds are not)."""

    def __init__(self, streams: RandomStreams, robot: int):
        self._streams, self._robot = streams, int(robot)

    def generator(self, name: str, *index: int) -> np.random.Generator:
        return self._streams.generator(f"live.{name}", self._robot, *index)

    def seed_sequence(self, name: str, *index: int) -> np.random.SeedSequence:
        return self._streams.seed_sequence(name, *index)  # per-link base delays: one value per link, as simulated


def unsupported(network: NetworkConfig) -> str | None:
    """The first ``network`` field live mode cannot honour, as 'field: why', or None."""
    if network.capacity.bitrate_bps is not None:
        return "network.capacity.bitrate_bps: transmit queues are not modelled in live mode"
    if network.capacity.collisions:
        return "network.capacity.collisions: collisions are not modelled in live mode"
    if network.occlusion.robots or network.occlusion.walls:
        return "network.occlusion: occlusion is not modelled in live mode"
    return None


class LiveRadio:
    """Robot ``robot``'s radio over ``sock`` to ``addresses`` (one (host, port) per robot)."""

    def __init__(self, robot: int, incarnation: int, network: NetworkConfig, faults: FaultTimeline,
                 streams: RandomStreams, trace: PositionTrace, addresses: list[tuple[str, int]],
                 sock: socket.socket, log: RobotLog, now: Callable[[], float],
                 later: Callable[[float, Callable[[], None]], object]):
        self.robot = int(robot)
        self.incarnation = int(incarnation)
        self.n = len(addresses)
        self.addresses = addresses
        self.sock = sock
        self.log = log
        self.faults = faults
        self.trace = trace
        self._now = now
        self._later = later
        own = RobotStreams(streams, robot)
        self.latency = latency_model(network.latency, own)
        self.loss = loss_model(network.loss, own)
        self._dup_p = float(network.duplicate_p)
        self._dup = Draws(own.generator("net.duplicate")) if self._dup_p > 0 else None
        self.radii_m = network.radii_m(self.n)
        self._mode = network.range_check
        margin = network.delivery_margin_m if self._mode == "delivery" else 0.0
        self._reach_m = self.radii_m[self.robot] + margin
        self._fifo = network.ordering == "fifo"
        self._last_tx = -math.inf
        self._last_link: dict[int, float] = {}
        self.seq = 0
        self.sent_datagrams = 0

    # ------------------------------------------------------------------ sending

    def receivers(self, t_s: float) -> tuple[list[int], list[float]]:
        """Robots within reach of this one at run time ``t_s`` (ascending) and their distances, metres."""
        pos = self.trace.at(t_s)
        d = np.hypot(pos[:, 0] - pos[self.robot, 0], pos[:, 1] - pos[self.robot, 1])
        near = [j for j in np.flatnonzero(d <= self._reach_m).tolist() if j != self.robot]
        return near, [float(d[j]) for j in near]

    def broadcast(self, message) -> None:
        """Send ``message`` now (the host's broadcast port)."""
        t = self._now()
        seq = self.seq
        self.seq += 1
        log = self.log
        recv, dists = self.receivers(t)
        log.write("send", t, self.incarnation, seq, message.kind, int(message.size_bytes()), recv)
        if not recv:
            return
        state = self.faults.link_state(t) if self.faults.has_link_faults else None
        if state is not None and self.robot in state.radio_off:
            log.write("drop", t, self.incarnation, seq, "blackout", recv)
            return
        if state is not None and state.cuts:
            cut = [j for j in recv if state.blocked(self.robot, j)]
            if cut:
                log.write("drop", t, self.incarnation, seq, "partition", cut)
                keep = [k for k, j in enumerate(recv) if j not in cut]
                recv, dists = [recv[k] for k in keep], [dists[k] for k in keep]
        if recv:
            kept, lost = self.loss.split(self.robot, recv, dists if self.loss.needs_distance else None)
            if lost:
                log.write("drop", t, self.incarnation, seq, "loss", list(lost))
            recv = list(kept)
        if not recv:
            return
        envelope = Envelope(self.robot, self.incarnation, seq, t)
        data = encode(envelope, message)
        if self.latency.per_copy:
            arrivals = [(j, self._fifo_link(j, t + d)) for j, d in zip(recv, self.latency.delays(self.robot, recv))]
        else:
            at = t + self.latency.delay(self.robot, recv[0])
            if self._fifo:
                at = max(at, self._last_tx)
                self._last_tx = at
            arrivals = [(j, at) for j in recv]
        by_time: dict[float, list[int]] = {}
        for j, at in arrivals:
            by_time.setdefault(at, []).append(j)
        for at, group in by_time.items():
            self._later(at - t, lambda group=group, data=data, seq=seq: self._transmit(group, data, seq, False))
        if self._dup is not None:
            dup = [j for j, u in zip(recv, self._dup.take(len(recv))) if u < self._dup_p]
            if dup:
                dup_data = encode(Envelope(self.robot, self.incarnation, seq, t, duplicate=True), message)
                for j in dup:
                    first = dict(arrivals)[j]
                    at = max(first, t + self.latency.delay(self.robot, j))
                    self._later(at - t, lambda j=j, seq=seq: self._transmit([j], dup_data, seq, True))

    def _fifo_link(self, j: int, at: float) -> float:
        if self._fifo:
            at = max(at, self._last_link.get(j, at))
            self._last_link[j] = at
        return at

    def _transmit(self, group: list[int], data: bytes, seq: int, dup: bool) -> None:
        self.log.write("tx", self._now(), self.incarnation, seq, group, int(dup))
        for j in group:
            try:
                self.sock.sendto(data, self.addresses[j])
                self.sent_datagrams += 1
            except OSError:
                pass  # a full buffer or a refused port: the copy is lost on the real network (the merge counts it)

    # ------------------------------------------------------------------ receiving

    def verdict(self, envelope: Envelope, running: bool, t_s: float) -> str | None:
        """Why a copy arriving now is dropped ('crashed', 'blackout', 'out_of_range', 'ghost'), or None."""
        if not running:
            return "crashed"
        if self.faults.has_link_faults and self.robot in self.faults.link_state(t_s).radio_off:
            return "blackout"
        if self._mode != "send":
            pos = self.trace.at(t_s)
            sender = envelope.sender
            d = math.hypot(*(pos[sender] - pos[self.robot]))
            if d > self.radii_m[sender]:
                return "ghost" if self._mode == "delivery" else "out_of_range"
        return None
