"""The broadcast medium: who hears a message, whether, and when.

``Medium.broadcast(sender, message)`` is called by the kernel at ``env.now``. The candidate receivers
are the robots within the sender's transmit radius at that moment. Each copy then passes, in this
order (the first that fails names the drop reason in the journal):

  at send time      crashed (sender down), blackout (sender's radio off), queue_full (transmit queue),
                    partition (a cut between the two), occluded (a body or wall in the way), loss
  at delivery time  crashed (receiver down, or the sender died before its message left the radio),
                    blackout (receiver's radio off), out_of_range (``range_check: both``), collision

With ``range_check: delivery`` the range is judged only at delivery: candidates are the robots
within radius + ``delivery_margin_m`` at send time, every verdict waits for the delivery time, and a
candidate out of range then was never a receiver (no journal row). So for every message, the copies
in the journal are exactly the robots in range at the configured check time, and each copy is either
delivered or dropped for exactly one reason.

Deliveries are SimPy events scheduled on the environment's heap, one per message (latency drawn per
transmission) or one per copy (per receiver), never a process. Every random decision comes from the
seeded streams ``net.loss``, ``net.latency``, ``net.duplicate`` and ``net.link``, and every outcome is
journaled, so the same scenario and seed give a byte-identical ``messages.csv``.
"""

from __future__ import annotations

import math
from heapq import heappush
from typing import Callable, Sequence

import networkx as nx
import numpy as np
import simpy
from simpy.events import NORMAL, Event

from ..core.rng import RandomStreams
from ..protocols.base import Message
from ..scenario.faults import FaultsConfig
from ..scenario.network import NetworkConfig
from .capacity import Collisions, TxQueues
from .draws import Draws
from .faults import FaultTimeline, LinkState
from .graph import hearing_digraph, radius_graph, squared_distances
from . import journal as journal_module
from .journal import (
    KEY_SHIFT,
    BLACKOUT,
    COLLISION,
    CRASHED,
    DELIVER,
    LOSS,
    OCCLUDED,
    OUT_OF_RANGE,
    PARTITION,
    QUEUE_FULL,
    MessageJournal,
)
from .models import Bernoulli, latency_model, loss_model
from .neighbours import Neighbourhoods
from .occlusion import Segment, blocked_by_robots, blocked_by_walls

#: Verdict of a candidate that turned out to be out of range at delivery under ``range_check: delivery``.
_NOT_A_RECEIVER = -1
_CODE_ORDER = (DELIVER, OUT_OF_RANGE, LOSS, PARTITION, BLACKOUT, COLLISION, QUEUE_FULL, CRASHED, OCCLUDED)
_CODE_RANK = {code: rank for rank, code in enumerate(_CODE_ORDER)}
_LOSS_BITS = LOSS << 1  #: a loss entry's key, less the message id
_DELIVER_BITS = DELIVER << 1  #: a delivery's key, less the message id and duplicate flag


class _Arrival(Event):
    """Copies of one message due at one instant: a bare event with the medium's callback.

    All arrivals share one callbacks list: SimPy only swaps an event's ``callbacks`` attribute for None
    when it fires and never mutates the list, and nothing else ever sees these events.
    """

    def __init__(self, env: simpy.Environment, callbacks: list, payload: tuple):
        # Event.__init__ inlined, as simpy.Timeout does, because there is one of these per delivery.
        self.env = env
        self.callbacks = callbacks
        self._value = None
        self._ok = True
        self.payload = payload


class Medium:
    """Asynchronous broadcast over a radius graph with latency, loss, capacity and faults.

    ``positions()`` returns the current (N, 2) positions in metres (read at send and delivery time; it
    should be cheap: the array the kernel updates each physics tick). ``deliver(receiver, message)`` is
    called at delivery time. ``faults`` is the ``faults`` section or a ready ``FaultTimeline``.
    ``obstacles`` are wall segments for ``occlusion.walls``; ``body_radius_m`` sizes robot bodies for
    ``occlusion.robots``. ``snapshots``: ``positions()`` hands out a new array whenever positions change
    and never changes one it handed out (as ``World.positions`` does), so an array already seen needs no
    comparison; without it every broadcast compares the positions' bytes with the last ones.
    """

    def __init__(
        self,
        env: simpy.Environment,
        config: NetworkConfig,
        faults: FaultsConfig | FaultTimeline,
        streams: RandomStreams,
        n_robots: int,
        positions: Callable[[], np.ndarray],
        deliver: Callable[[int, Message], None],
        journal: MessageJournal,
        obstacles: Sequence[Segment] | None = None,
        body_radius_m: float = 0.058,
        snapshots: bool = False,
    ):
        self.env = env
        self.config = config
        self.n_robots = n = int(n_robots)
        self.journal = journal
        self._positions = positions
        self._deliver = deliver
        self.faults = faults if isinstance(faults, FaultTimeline) else FaultTimeline(faults, n, streams)
        self.radii_m: list[float] = config.radii_m(n)  #: transmit radius per robot, metres
        self._r2 = [r * r for r in self.radii_m]
        self._mode = config.range_check
        margin = config.delivery_margin_m if self._mode == "delivery" else 0.0
        self._reach2 = [(r + margin) ** 2 for r in self.radii_m]
        self.latency = latency_model(config.latency, streams)
        self.loss = loss_model(config.loss, streams)
        self._dup_p = config.duplicate_p
        self._dup = Draws(streams.generator("net.duplicate")) if self._dup_p > 0 else None
        cap = config.capacity
        self.queues = TxQueues(n, cap.bitrate_bps, cap.queue_limit) if cap.bitrate_bps else None
        self.collisions = Collisions(n) if cap.collisions else None
        self._body = float(body_radius_m)
        self._occlude_robots = config.occlusion.robots
        walls = np.asarray(obstacles if obstacles is not None else [], dtype=float).reshape(-1, 2, 2)
        self._walls = walls if config.occlusion.walls and len(walls) else None
        self._fifo = config.ordering == "fifo"
        self._last_tx = [-math.inf] * n
        # Latency per copy, FIFO: per sender, the last arrival time on each link (receiver -> time) and the
        # latest arrival on any of its links. Once that has passed, no earlier copy can hold a new one back.
        self._links: list[dict[int, float] | tuple] = [{} for _ in range(n)]  # a (receivers, times) pair until read
        self._tx_max = [-math.inf] * n
        self._crashed = [False] * n
        self._n_crashed = 0
        self._crash_times: list[list[float]] = [[] for _ in range(n)]
        self._link_faults = self.faults.has_link_faults
        self._link = self.faults.link_state(-math.inf)
        self._nbrs = Neighbourhoods(positions, self._reach2, distances=self.loss.needs_distance)
        self._snapshots = bool(snapshots)
        self._callbacks = [self._arrive]
        self._copy_callbacks = [self._arrive_copy]
        self._pool: list[_Arrival] = []  # fired arrivals, reused by _event
        self._copy_pool: list[_Arrival] = []  # fired single-copy arrivals
        # SimPy's heap and event counter: arrivals are pushed as env.schedule pushes them, without its call.
        self._queue, self._eid = env._queue, env._eid
        hot = journal.appenders()
        self._jt, self._jk, self._jr = hot.t, hot.key, hot.receivers
        self._jsender, self._jbytes, self._jkind, self._msenders = hot.sender, hot.nbytes, hot.kind, hot.senders
        self._compact_at = journal.n_messages + journal_module.CHUNK_ENTRIES - 1  # compact after this id's send
        self._draw = self.latency.draw
        #: lean broadcasts schedule one arrival per transmission directly
        self._lean_tx = not self.latency.per_copy and self._dup is None
        #: lean broadcasts with latency per copy schedule a bare event per copy (``_schedule_copies``)
        self._lean_copies = self.latency.per_copy and self._dup is None
        loss = self.loss
        #: Bernoulli loss with 0 < p < 1, whose split the lean path inlines (None: call ``loss.split``)
        self._bernoulli_p = loss.p if type(loss) is Bernoulli and 0.0 < loss.p < 1.0 else None
        self._loss_take = loss._take if self._bernoulli_p is not None else None
        self._delays = self.latency.delays
        self._one = [(j,) for j in range(n)]  # each robot's receivers tuple for one copy, shared
        plain = self._mode == "send" and self.collisions is None and self.queues is None
        #: broadcasts need only the loss check when the sender is up and no link fault holds
        self._lean = plain and not self._occlude_robots and self._walls is None
        #: arrivals need no check while no robot is down and no radio is off
        self._simple_arrival = plain
        capacity = self.collisions is not None or self.queues is not None
        #: broadcasts that only the transmit queue, loss and (at arrival) collisions can stop, with one
        #: arrival per transmission: ``_broadcast_capacity``
        self._lean_capacity = (
            capacity and self._mode == "send" and not self._occlude_robots and self._walls is None
            and not self.latency.per_copy and self._dup is None
        )
        #: arrivals whose only check is collisions while no robot is down and no radio is off
        self._collision_arrival = capacity and self._mode == "send"

    # ----------------------------------------------------------------- state

    def set_crashed(self, robot: int, crashed: bool) -> None:
        """Mark ``robot`` down or back up at ``env.now``; a crash also empties its transmit queue."""
        if crashed == self._crashed[robot]:
            return
        self._crashed[robot] = crashed
        self._n_crashed += 1 if crashed else -1
        if crashed:
            self._crash_times[robot].append(self.env.now)
            if self.queues is not None:
                self.queues.clear(robot)

    def is_crashed(self, robot: int) -> bool:
        return self._crashed[robot]

    def _link_state(self, now: float) -> LinkState:
        state = self._link
        if not state.start_s <= now < state.end_s:
            state = self._link = self.faults.link_state(now)
        return state

    # ----------------------------------------------------------------- sending

    def broadcast(self, sender: int, message: Message) -> int:
        """Send ``message`` from ``sender`` now; returns its message id. Outcomes go to the journal."""
        now = self.env._now
        nbytes = message.size_bytes()
        # journal.send inlined: the send entry and the message's columns, appended.
        mid = len(self._msenders)
        kb = mid << KEY_SHIFT
        self._jt(now)
        self._jk(kb)
        self._jsender(sender)
        self._jbytes(nbytes)
        self._jkind(message.kind)
        if mid >= self._compact_at:
            self.journal.compact()
            self._compact_at = mid + journal_module.CHUNK_ENTRIES
        # Neighbourhoods.now inlined: reread positions, redo the cached work only if they changed (with
        # snapshots, an array already seen has not: its bytes are compared once, at its first broadcast).
        nbrs = self._nbrs
        pos = self._positions()
        if pos is not nbrs.seen or not self._snapshots:
            nbrs.seen = pos
            pkey = pos.tobytes()
            if pkey != nbrs._key:
                nbrs._changed(pos, pkey)
        found = nbrs._found.get(sender)
        recv, d2 = found if found is not None else nbrs.of(sender)
        if not recv:
            return mid
        state = self._link_state(now) if self._link_faults else None
        if self._lean and (state is None or state.quiet) and not self._crashed[sender]:
            # Nothing but loss can stop a copy at send time: every receiver's verdict from one block of draws.
            p = self._bernoulli_p
            if p is not None:
                # Bernoulli.split inlined (the same draws, the same verdicts).
                us = self._loss_take(len(recv))
                lost = [j for j, u in zip(recv, us) if u < p]
                if lost:
                    recv = tuple([j for j, u in zip(recv, us) if u >= p])
            else:
                recv, lost = self.loss.split(sender, recv, [q**0.5 for q in d2] if self.loss.needs_distance else None)
            if lost:
                self._jt(now)
                self._jk(kb | _LOSS_BITS)
                self._jr(tuple(lost))
                if not recv:
                    return mid
            if not self._lean_tx:
                if self._lean_copies:
                    self._schedule_copies(now, kb, message, sender, recv, now)
                else:
                    self._schedule(now, mid, message, sender, recv, None, now)
                return mid
            # _schedule_transmission inlined: one arrival for every copy, pushed on SimPy's heap.
            t = now + self._draw()
            if self._fifo:
                last = self._last_tx[sender]
                if t < last:
                    t = last
            delay = t - now
            if now + delay < t or delay < 0.0:
                delay, t = self._at(now, t)
            if self._fifo:
                self._last_tx[sender] = now + delay
            payload = (mid, message, sender, recv if type(recv) is tuple else tuple(recv), None, False, now, now)
            pool = self._pool
            if pool:
                event = pool.pop()
                event.callbacks = self._callbacks
                event.payload = payload
            else:
                event = _Arrival(self.env, self._callbacks, payload)
            heappush(self._queue, (now + delay, NORMAL, next(self._eid), event))
            return mid
        if self._lean_capacity and (state is None or state.quiet) and not self._crashed[sender]:
            return self._broadcast_capacity(now, mid, kb, message, nbytes, sender, recv, d2)
        return self._broadcast_checked(now, mid, message, nbytes, sender, recv, d2, state)

    def _broadcast_capacity(
        self, now: float, mid: int, kb: int, message: Message, nbytes: int, sender: int, recv: tuple[int, ...],
        d2: list[float],
    ) -> int:
        """``broadcast`` when only the transmit queue and loss can stop a copy at send time (sender up, no
        link fault, no occlusion, range judged at send, latency per transmission): ``_broadcast_checked``'s
        verdicts, draws and journal entries in its order, without its general verdict lists."""
        window = None
        if self.queues is not None:
            window = self.queues.enqueue(sender, now, nbytes)
            if window is None:
                self._jt(now)
                self._jk(kb | QUEUE_FULL << 1)
                self._jr(recv)
                return mid
        kept, lost = self.loss.split(sender, recv, [q**0.5 for q in d2] if self.loss.needs_distance else None)
        if lost:
            self._jt(now)
            self._jk(kb | _LOSS_BITS)
            self._jr(tuple(lost))
            if not kept:
                return mid
            recv = tuple(kept)
        tx_start, tx_end = window if window is not None else (now, now)
        if self.collisions is not None:
            self.collisions.add(mid, recv, tx_start, tx_end, now)
        self._schedule_transmission(now, mid, message, sender, recv, None, tx_end)
        return mid

    def _broadcast_checked(
        self, now: float, mid: int, message: Message, nbytes: int, sender: int, recv: Sequence[int], d2: list[float],
        state: LinkState | None,
    ) -> int:
        """``broadcast`` with every send-time check (faults, capacity, occlusion, deferred verdicts)."""
        defer = self._mode == "delivery"
        code = 0
        if self._crashed[sender]:
            code = CRASHED
        elif state is not None and sender in state.radio_off:
            code = BLACKOUT
        window = None
        if not code and self.queues is not None:
            window = self.queues.enqueue(sender, now, nbytes)
            if window is None:
                code = QUEUE_FULL
        if code:
            if not defer:
                self.journal.record(now, code, mid, tuple(recv))
                return mid
            verdict = [code] * len(recv)
        else:
            verdict = self._send_verdicts(self._nbrs.pos, d2, sender, recv, state)
        if not defer and any(verdict):
            self._record_groups(now, mid, recv, verdict)
            recv = [j for j, v in zip(recv, verdict) if not v]
            if not recv:
                return mid
            verdict = None
        elif not any(verdict):
            verdict = None
        tx_start, tx_end = window if window is not None else (now, now)
        if self.collisions is not None:
            passed = recv if verdict is None else [j for j, v in zip(recv, verdict) if not v]
            self.collisions.add(mid, passed, tx_start, tx_end, now)
        self._schedule(now, mid, message, sender, recv, verdict, tx_end)
        return mid

    def _send_verdicts(
        self, pos: np.ndarray, d2: list[float], sender: int, recv: Sequence[int], state: LinkState | None
    ) -> list[int]:
        """Per-copy send-time verdicts: 0 (passes) or the drop code, in the documented order."""
        verdict = [0] * len(recv)
        if state is not None and state.cuts:
            for k, j in enumerate(recv):
                if state.blocked(sender, j):
                    verdict[k] = PARTITION
        if self._occlude_robots:
            near = np.flatnonzero(squared_distances(pos, sender) <= (math.sqrt(self._reach2[sender]) + self._body) ** 2)
            for k in np.flatnonzero(blocked_by_robots(pos, sender, recv, self._body, near)).tolist():
                verdict[k] = verdict[k] or OCCLUDED
        if self._walls is not None:
            for k in np.flatnonzero(blocked_by_walls(pos, sender, recv, self._walls)).tolist():
                verdict[k] = verdict[k] or OCCLUDED
        alive = [k for k, v in enumerate(verdict) if not v] if any(verdict) else range(len(recv))
        if alive:
            targets = [recv[k] for k in alive]
            dists = [d2[k] ** 0.5 for k in alive] if self.loss.needs_distance else None
            lost = set(self.loss.split(sender, targets, dists)[1])
            for k in alive:
                if recv[k] in lost:
                    verdict[k] = LOSS
        return verdict

    @staticmethod
    def _at(now: float, t: float) -> tuple[float, float]:
        """The delay from ``now`` whose arrival ``now + delay`` (as SimPy adds it) is at least ``t``,
        and that arrival time."""
        d = t - now if t > now else 0.0
        while now + d < t:
            d = math.nextafter(d, math.inf)
        return d, now + d

    def _schedule_transmission(
        self, now: float, mid: int, message: Message, sender: int, recv: tuple[int, ...], verdict: list[int] | None,
        tx_end: float,
    ) -> float:
        """Schedule one arrival of every copy (latency per transmission); returns its time."""
        t = tx_end + self._draw()
        if self._fifo:
            last = self._last_tx[sender]
            if t < last:
                t = last
        delay = t - now
        if now + delay < t or delay < 0.0:
            delay, t = self._at(now, t)
        else:
            t = now + delay
        if self._fifo:
            self._last_tx[sender] = t
        self.env.schedule(self._event((mid, message, sender, recv, verdict, False, now, tx_end)), NORMAL, delay)
        return t

    def _event(self, payload: tuple) -> _Arrival:
        """An arrival event carrying ``payload``: a fired one reused, or a new one."""
        pool = self._pool
        if pool:
            event = pool.pop()
            event.callbacks = self._callbacks
            event.payload = payload
            return event
        return _Arrival(self.env, self._callbacks, payload)

    def _schedule(
        self, now: float, mid: int, message: Message, sender: int, recv: Sequence[int], verdict: list[int] | None,
        tx_end: float,
    ) -> None:
        """Schedule arrivals: one event per message (latency per transmission) or one per copy, then
        duplicates. ``verdict`` holds deferred send-time verdicts (None: every copy passed)."""
        env, latency, fifo, at, event = self.env, self.latency, self._fifo, self._at, self._event
        passed = recv if verdict is None else [j for j, v in zip(recv, verdict) if not v]
        if not latency.per_copy:
            t = self._schedule_transmission(now, mid, message, sender, tuple(recv), verdict, tx_end)
            first = dict.fromkeys(passed, t) if self._dup is not None else None
        elif verdict is None and self._dup is None and self._simple_arrival:
            # Every copy passed and lands on its own: a lean event per copy.
            self._schedule_copies(now, mid << KEY_SHIFT, message, sender, recv, tx_end)
            first = None
        else:
            schedule, links = env.schedule, self._link_times(sender)
            delays = latency.delays(sender, recv)
            first = {} if self._dup is not None else None
            top = self._tx_max[sender]
            for k, j in enumerate(recv):
                t = tx_end + delays[k]
                if fifo:
                    prev = links.get(j, t)
                    if t < prev:
                        t = prev
                delay = t - now
                if now + delay < t or delay < 0.0:
                    delay, t = at(now, t)
                else:
                    t = now + delay
                if fifo:
                    links[j] = t
                    if t > top:
                        top = t
                v = None if verdict is None or not verdict[k] else (verdict[k],)
                schedule(event((mid, message, sender, (j,), v, False, now, tx_end)), NORMAL, delay)
                if first is not None and v is None:
                    first[j] = t
            self._tx_max[sender] = top
        if first:
            p = self._dup_p
            for (j, t_first), u in zip(first.items(), self._dup.take(len(first))):
                if u < p:
                    delay, _ = at(now, max(t_first, tx_end + latency.delay(sender, j)))
                    payload = (mid, message, sender, (j,), None, True, now, tx_end)
                    env.schedule(self._event(payload), NORMAL, delay)

    def _schedule_copies(
        self, now: float, kb: int, message: Message, sender: int, recv: Sequence[int], tx_end: float
    ) -> None:
        """One bare event per copy, every copy having passed the send-time checks (latency per copy, no
        duplicates), pushed on SimPy's heap; ``kb`` is the message's journal key."""
        queue, eid, pool, callbacks, one = self._queue, self._eid, self._copy_pool, self._copy_callbacks, self._one
        env, at = self.env, self._at
        delays = self._delays(sender, recv)
        fifo = self._fifo
        fresh = fifo and now >= self._tx_max[sender]  # every earlier copy of this sender has arrived
        links = self._link_times(sender) if fifo and not fresh else None
        times: list[float] = []
        top = self._tx_max[sender]
        for j, d in zip(recv, delays):
            t = tx_end + d
            if fifo and not fresh:
                prev = links.get(j, t)
                if t < prev:
                    t = prev
            delay = t - now
            if now + delay < t or delay < 0.0:
                delay, t = at(now, t)
            t = now + delay
            payload = (kb, message, j, one[j], sender, now, tx_end)
            if pool:
                ev = pool.pop()
                ev.callbacks = callbacks
                ev.payload = payload
            else:
                ev = _Arrival(env, callbacks, payload)
            heappush(queue, (t, NORMAL, next(eid), ev))
            if fresh:
                times.append(t)
            elif fifo:
                links[j] = t
                if t > top:
                    top = t
        if fresh:
            # The old link times have all passed: they can never hold a copy back again.
            self._links[sender] = (recv, times)  # made a dict only if a later send needs it (_link_times)
            self._tx_max[sender] = max(times)
        elif fifo:
            self._tx_max[sender] = top

    def _link_times(self, sender: int) -> dict[int, float]:
        """``sender``'s last arrival time on each of its links (receiver -> seconds), for FIFO ordering."""
        links = self._links[sender]
        if type(links) is tuple:
            links = self._links[sender] = dict(zip(*links))
        return links  # type: ignore[return-value]

    # ----------------------------------------------------------------- delivering

    def _arrive_copy(self, event: _Arrival) -> None:
        """One copy that passed every send-time check, on its own event (per-copy latency)."""
        kb, message, j, rj, sender, t_send, tx_end = event.payload
        self._copy_pool.append(event)
        if self._n_crashed == 0 and (not self._link_faults or not self._link_state(self.env._now).radio_off):
            self._jt(self.env._now)
            self._jk(kb | _DELIVER_BITS)
            self._jr(rj)
            self._deliver(j, message)
            return
        self._land(kb >> KEY_SHIFT, message, sender, rj, None, False, t_send, tx_end)

    def _arrive(self, event: _Arrival) -> None:
        payload = event.payload
        # SimPy is done with a fired event once its callbacks ran; reuse it for a later arrival.
        self._pool.append(event)
        if payload[4] is None and self._simple_arrival and self._n_crashed == 0:
            now = self.env._now
            if not self._link_faults or not self._link_state(now).radio_off:
                mid, message, _, recv, _, dup, _, _ = payload
                self._jt(now)
                self._jk(mid << KEY_SHIFT | _DELIVER_BITS | dup)
                self._jr(recv)
                deliver = self._deliver
                for j in recv:
                    deliver(j, message)
                return
        if payload[4] is None and self._collision_arrival and self._n_crashed == 0:
            mid, message, sender, recv, _, dup, t_send, tx_end = payload
            now = self.env._now
            if (not self._link_faults or not self._link_state(now).radio_off) and (
                tx_end <= t_send or not self._crash_times[sender]
            ):
                self._arrive_unless_collided(now, mid, message, recv, dup)
                return
        self._land(*payload)

    def _arrive_unless_collided(self, now: float, mid: int, message: Message, recv: tuple[int, ...], dup: bool) -> None:
        """``_land`` for copies whose only possible drop is a collision (nobody down, no radio off, range
        judged at send): the delivered copies journaled, then the collided ones, then the deliveries."""
        hit = self.collisions._hit if self.collisions is not None and not dup else None
        kb = mid << KEY_SHIFT
        if hit and any((mid, j) in hit for j in recv):
            collided = self.collisions.collided
            lost = [j for j in recv if collided(mid, j)]
            recv = tuple([j for j in recv if j not in lost])
            if recv:
                self._jt(now)
                self._jk(kb | _DELIVER_BITS | dup)
                self._jr(recv)
            self._jt(now)
            self._jk(kb | COLLISION << 1 | dup)
            self._jr(tuple(lost))
        else:
            self._jt(now)
            self._jk(kb | _DELIVER_BITS | dup)
            self._jr(recv)
        deliver = self._deliver
        for j in recv:
            deliver(j, message)

    def _land(
        self, mid: int, message: Message, sender: int, recv: Sequence[int], verdict: tuple | None, dup: bool,
        t_send: float, tx_end: float,
    ) -> None:
        """Journal and deliver the copies of ``mid`` to ``recv`` arriving now (``verdict``: deferred send-time
        verdicts, None when every copy passed) with every arrival check."""
        now = self.env.now
        verdict = list(verdict) if verdict is not None else [0] * len(recv)
        verdict = self._arrival_verdicts(now, sender, recv, verdict, dup, t_send, tx_end, mid)
        self._record_groups(now, mid, recv, verdict, dup)
        deliver = self._deliver
        for j, v in zip(recv, verdict):
            if v == DELIVER:
                deliver(j, message)

    def _arrival_verdicts(
        self, now: float, sender: int, recv: Sequence[int], verdict: list[int], dup: bool, t_send: float, tx_end: float,
        mid: int,
    ) -> list[int]:
        """Final verdict per copy: DELIVER, a drop code, or _NOT_A_RECEIVER."""
        if self._mode != "send":
            nbrs = self._nbrs
            nbrs.refresh()
            r2 = self._r2[sender]
            outside = [nbrs.d2(sender, j) > r2 for j in recv]
        else:
            outside = [False] * len(recv)
        collided = [False] * len(recv)
        if self.collisions is not None and not dup:
            hit = self.collisions.collided
            collided = [not v and hit(mid, j) for j, v in zip(recv, verdict)]
        died = tx_end > t_send and any(t_send <= c < tx_end for c in self._crash_times[sender])
        state = self._link_state(now) if self._link_faults else None
        crashed = self._crashed
        for k, j in enumerate(recv):
            if self._mode == "delivery" and outside[k]:
                verdict[k] = _NOT_A_RECEIVER
            elif verdict[k]:
                continue
            elif died or crashed[j]:
                verdict[k] = CRASHED
            elif state is not None and j in state.radio_off:
                verdict[k] = BLACKOUT
            elif outside[k]:
                verdict[k] = OUT_OF_RANGE
            elif collided[k]:
                verdict[k] = COLLISION
            else:
                verdict[k] = DELIVER
        return verdict

    def _record_groups(self, now: float, mid: int, recv: Sequence[int], verdict: Sequence[int], dup: bool = False) -> None:
        """Journal the copies of ``mid`` grouped by verdict, in ``_CODE_ORDER`` (verdicts 0 and
        _NOT_A_RECEIVER are not recorded)."""
        groups: dict[int, list[int]] = {}
        for j, v in zip(recv, verdict):
            if v > 0:
                groups.setdefault(v, []).append(j)
        record = self.journal.record
        for code in sorted(groups, key=_CODE_RANK.__getitem__):
            record(now, code, mid, tuple(groups[code]), dup)

    # ----------------------------------------------------------------- analysis

    def graph(self, now: float | None = None) -> nx.Graph:
        """The radius graph of current positions: nodes with ``pos``, ``crashed``, ``radio_off``; edges
        (mutual range) with ``dist_m`` and ``cut`` (a partition at ``now`` blocks either direction)."""
        t = self.env.now if now is None else now
        state = self.faults.link_state(t)
        g = radius_graph(self._positions(), self.radii_m)
        for i, attrs in g.nodes(data=True):
            attrs["crashed"] = self._crashed[i]
            attrs["radio_off"] = i in state.radio_off
        for i, j, attrs in g.edges(data=True):
            attrs["cut"] = state.blocked(i, j) or state.blocked(j, i)
        return g

    def hearing(self, now: float | None = None) -> nx.DiGraph:
        """Directed graph of who can hear whom at ``now``: within the sender's radius, not cut, neither end
        crashed or blacked out (loss, occlusion and collisions aside)."""
        t = self.env.now if now is None else now
        state = self.faults.link_state(t)
        g = hearing_digraph(self._positions(), self.radii_m)
        down = {i for i in g if self._crashed[i] or i in state.radio_off}
        g.remove_edges_from([(i, j) for i, j in g.edges if i in down or j in down or state.blocked(i, j)])
        return g
