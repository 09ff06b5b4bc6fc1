"""Specification monitors: the built-in components' rules, checked against the component a stack uses.

A stack built on the shipped components (``protocols.stack.Stack`` and the rules it holds) must
behave as those components are specified, whatever it overrides. Each monitor here follows one robot
through its events, keeps what the specification needs to remember (what was heard when, what was
last announced, which gossip was already counted) and, after every event, names the first rule the
robot broke. A monitor applies only to robots that carry its component, so a protocol of your own
that shares none of them is checked by the generic checks and its own ``INVARIANTS`` alone.

Rules (times are local seconds):

* ``ewma``: P is the EWMA of the predictions received since the start, with the stack's alpha ramp.
* ``neighbours``: the live set a step or a quiet check reports is exactly the other robots heard
  less than ``neighbour_ttl_s`` ago (never the robot itself).
* ``counter``: a Stage-1 belief is ``count_k >= hyst`` of its hysteresis counter, at most one count is
  non-zero, counts move only at a step and then by one qualifying step (+1, the others reset), one
  failing step (-1, floored at 0) or not at all; for Sample-and-Hold the step's verdict is the one
  its thresholds give on (I, n_i).
* ``trigger``: a Sample-and-Hold step fires exactly when the event-trigger rule says so.
* ``gossip``: the gossip bits never hold a class the own belief rejects; once the gossip state
  (epoch, bits) differs from the last one the robot broadcast, an announcement is pending (the
  merge timer) and the merge timer broadcasts it.
* ``gossip-anomaly``: the anomaly count moves only when a gossip message is counted (once per
  neighbour and epoch, epochs not older than its own) and then by ``up`` per disagreement and
  ``-down`` per agreement, floored at 0.
* ``ibs-claim``: at a step, a free lane whose membership of the robot disagrees with its belief is
  claimed (epoch + 1, the robot as owner, members kept); a commit sets the robot's own membership as
  its belief wants and frees the token.
* ``ibs-anomaly``: the anomaly count moves only at a step: ``-down`` when the robot believes the
  class of the largest lane holding another robot, ``+up`` when it does not.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from syncsbc.protocols.anomaly import AnomalyCounter
from syncsbc.protocols.base import Broadcast, MessageReceived, PredictionReady, SetTimer, Started, TimerFired
from syncsbc.protocols.belief.sample_hold import SampleHoldBelief, verdict
from syncsbc.protocols.smoothing import Ewma
from syncsbc.protocols.stack import STEP, Stack
from syncsbc.protocols.sync.gossip import BooleanGossip, GossipMessage
from syncsbc.protocols.sync.ibs import FREE, Ibs, Lane
from syncsbc.protocols.trigger import EventTrigger, self_disagreement, trigger_fires

CHECK = "specs"
_TOL = 1e-9
GOSSIP_MERGE = "gossip.merge"
GOSSIP_ROLL = "gossip.roll"
QUIET_TIMERS = ("gossip.quiet", "ibs.quiet")


def _timer(event: Any, name: str) -> bool:
    return isinstance(event, TimerFired) and event.name == name


class Monitor:
    """One rule for one robot. ``applies(proto)`` says whether the robot carries the component."""

    name = "spec"

    @staticmethod
    def applies(proto: Any) -> bool:
        return isinstance(proto, Stack)

    def __init__(self, proto: Any):
        self.reset(proto, 0.0)

    def reset(self, proto: Any, now: float) -> None:
        """Forget everything (a Started event)."""

    def observe(self, proto, now, before, after, event, actions) -> str | None:
        raise NotImplementedError


class EwmaSpec(Monitor):
    name = "ewma"

    def reset(self, proto, now):
        self.ref = Ewma.from_params(proto.n_classes, proto.params.smoothing)

    def observe(self, proto, now, before, after, event, actions):
        if isinstance(event, PredictionReady):
            self.ref.update(np.asarray(event.p, dtype=float))
        want = self.ref.value
        want = np.zeros(proto.n_classes) if want is None else want
        if not np.allclose(after.P, want, rtol=1e-9, atol=1e-12):
            return f"P {np.round(after.P, 6).tolist()} is not the EWMA of the predictions ({np.round(want, 6).tolist()})"
        return None


class NeighbourSpec(Monitor):
    name = "neighbours"

    def reset(self, proto, now):
        self.heard: dict[int, float] = {}

    def observe(self, proto, now, before, after, event, actions):
        if isinstance(event, MessageReceived) and event.message.sender != proto.robot_id:
            self.heard[event.message.sender] = max(now, self.heard.get(event.message.sender, now))
        if not isinstance(event, TimerFired):
            return None
        key = "live" if event.name == STEP else "live_at_check" if event.name in QUIET_TIMERS else None
        if key is None or key not in after.extra:
            return None
        ttl = proto.params.consensus.neighbour_ttl_s
        want = tuple(sorted(j for j, t in self.heard.items() if now - t < ttl))
        got = tuple(after.extra[key])
        if proto.robot_id in got:
            return f"robot {proto.robot_id} lists itself among its live neighbours"
        if got != want:
            return f"live neighbours {list(got)} at t={now:g} s; heard within {ttl:g} s: {list(want)}"
        return None


def _counter(proto):
    rule = getattr(proto, "rule", None)
    return getattr(rule, "counter", None)


class CounterSpec(Monitor):
    name = "counter"

    @staticmethod
    def applies(proto):
        return isinstance(proto, Stack) and _counter(proto) is not None

    def reset(self, proto, now):
        self.counts = None

    def observe(self, proto, now, before, after, event, actions):
        counts = tuple(int(c) for c in after.extra.get("counts", ()))
        if not counts:
            return None
        prev = self.counts
        self.counts = counts
        hyst = int(proto.params.belief.hyst)
        believed = tuple(bool(x) for x in after.b)
        if believed != tuple(c >= hyst for c in counts):
            return f"internal belief {believed} is not counts {list(counts)} >= hyst {hyst}"
        if sum(1 for c in counts if c) > 1:
            return f"more than one non-zero hysteresis count {list(counts)}"
        if prev is None or isinstance(event, Started):
            return None
        if not _timer(event, STEP):
            return None if counts == prev else f"hysteresis counts moved on {type(event).__name__}"
        moves = _counter_moves(prev)
        if counts not in moves.values():
            return f"hysteresis counts went from {list(prev)} to {list(counts)}: no single qualifying or failing step"
        if not isinstance(proto.rule, SampleHoldBelief) or not after.extra.get("has_prediction"):
            return None
        p = proto.params.belief
        w, q, f = verdict(np.asarray(after.I, dtype=float), float(after.extra["n_i"]), p.tau, p.rho, p.tau_off, p.rho_off)
        want = moves[(w, "q")] if q else moves[(w, "f")] if f else prev
        if counts != want:
            verdict_name = "qualifies" if q else "fails" if f else "neither qualifies nor fails"
            return (f"hysteresis counts went from {list(prev)} to {list(counts)}; the step {verdict_name} class {w} "
                    f"(I={np.round(after.I, 4).tolist()}, n_i={float(after.extra['n_i']):.4g}) so they should be {list(want)}")
        return None


def _counter_moves(prev: tuple[int, ...]) -> dict[tuple[int, str], tuple[int, ...]]:
    moves: dict[tuple[int, str], tuple[int, ...]] = {(-1, "="): prev}
    for w in range(len(prev)):
        moves[(w, "q")] = tuple(c + 1 if k == w else 0 for k, c in enumerate(prev))
        moves[(w, "f")] = tuple(max(0, c - 1) if k == w else c for k, c in enumerate(prev))
    return moves


class TriggerSpec(Monitor):
    name = "trigger"

    @staticmethod
    def applies(proto):
        return isinstance(proto, Stack) and isinstance(getattr(proto, "trigger", None), EventTrigger)

    def observe(self, proto, now, before, after, event, actions):
        if not _timer(event, STEP) or not after.extra.get("has_prediction") or "fired" not in after.extra:
            return None
        p = proto.params.trigger
        fired = bool(after.extra["fired"])
        held_before = before.I if before.extra.get("last_trigger_s") is not None else None
        if held_before is None:
            want = True
        else:
            E = self_disagreement(after.P, held_before)
            known = bool(proto.table.states(now))
            want = trigger_fires(E, float(proto.trigger.last_n), p.sigma, has_neighbours=known)
            last = before.extra["last_trigger_s"]
            if want and now - last < p.min_interval_s:
                want = False
        if fired != want:
            return f"the event trigger {'fired' if fired else 'did not fire'} at t={now:g} s; its rule says it should{'' if want else ' not'}"
        return None


class GossipSpec(Monitor):
    name = "gossip"

    @staticmethod
    def applies(proto):
        return isinstance(getattr(proto, "gossip", None), BooleanGossip)

    def reset(self, proto, now):
        self.sent = (0, (False,) * proto.n_classes)
        self.pending = False

    def observe(self, proto, now, before, after, event, actions):
        if isinstance(event, Started):
            self.reset(proto, now)
        state = (int(after.extra["epoch"]), tuple(bool(x) for x in after.extra["bits"]))
        fired = _timer(event, GOSSIP_MERGE)
        if fired:
            self.pending = False
        for a in actions:
            if isinstance(a, SetTimer) and a.name == GOSSIP_MERGE:
                self.pending = True
            if isinstance(a, Broadcast) and isinstance(a.message, GossipMessage):
                self.sent = (int(a.message.epoch), tuple(bool(x) for x in a.message.bits))
        if any(z and not b for z, b in zip(state[1], after.b)):
            return f"gossip bits {state[1]} hold a class the internal belief {tuple(bool(x) for x in after.b)} rejects"
        if state != self.sent and not self.pending:
            what = "merge timer fired without broadcasting" if fired else "no announcement is pending"
            return f"gossip state (epoch {state[0]}, bits {state[1]}) differs from the last broadcast {self.sent} and {what}"
        return None


class GossipAnomalySpec(Monitor):
    name = "gossip-anomaly"

    @staticmethod
    def applies(proto):
        return isinstance(getattr(proto, "gossip", None), BooleanGossip) and isinstance(getattr(proto, "anomaly", None), AnomalyCounter)

    def reset(self, proto, now):
        self.counted: dict[int, int] = {}

    def observe(self, proto, now, before, after, event, actions):
        if isinstance(event, Started):
            self.reset(proto, now)
            return None if after.extra["anomaly_count"] == 0 else "anomaly count not 0 after a start"
        c0, c1 = float(before.extra["anomaly_count"]), float(after.extra["anomaly_count"])
        want = c0
        m = event.message if isinstance(event, MessageReceived) else None
        if isinstance(m, GossipMessage) and m.sender != proto.robot_id and len(m.bits) == proto.n_classes:
            if m.epoch >= before.extra["epoch"] and self.counted.get(m.sender, -1) < m.epoch:
                self.counted[m.sender] = int(m.epoch)
                b = [bool(x) for x in before.b]
                dis = sum(1 for z, x in zip(m.bits, b) if z and not x)
                agr = sum(1 for z, x in zip(m.bits, b) if z and x)
                a = proto.anomaly
                want = max(0.0, c0 + a.up * dis - a.down * agr)
        if abs(c1 - want) > _TOL:
            return f"anomaly count went from {c0:g} to {c1:g} on {type(event).__name__}; its rule gives {want:g}"
        return None


def _lanes(view) -> list[Lane]:
    return [Lane.from_wire(w) for w in view.extra["lanes"]]


class IbsClaimSpec(Monitor):
    name = "ibs-claim"

    @staticmethod
    def applies(proto):
        return isinstance(getattr(proto, "ibs", None), Ibs)

    def observe(self, proto, now, before, after, event, actions):
        if not _timer(event, STEP):
            return None
        me = proto.robot_id
        desired = [bool(x) for x in after.b]
        for k, (a, b) in enumerate(zip(_lanes(before), _lanes(after))):
            want = desired[k]
            if a.owner == me:
                if b.owner == FREE and b.epoch == a.epoch + 1:
                    members = a.members | {me} if want else a.members - {me}
                    if b.members != members:
                        return f"lane {k}: robot {me} committed members {sorted(b.members)}, its belief gives {sorted(members)}"
                continue
            if a.owner == FREE and (me in a.members) != want and b != Lane(a.epoch + 1, me, a.members):
                return (f"lane {k} is free and lists robot {me} {'' if me in a.members else 'not '}while its belief "
                        f"{'wants' if want else 'rejects'} class {k}, but the step did not claim it")
        return None


class IbsAnomalySpec(Monitor):
    name = "ibs-anomaly"

    @staticmethod
    def applies(proto):
        return isinstance(getattr(proto, "ibs", None), Ibs) and isinstance(getattr(proto, "anomaly", None), AnomalyCounter)

    def observe(self, proto, now, before, after, event, actions):
        if isinstance(event, Started):
            return None if after.extra["anomaly_count"] == 0 else "anomaly count not 0 after a start"
        c0, c1 = float(before.extra["anomaly_count"]), float(after.extra["anomaly_count"])
        want = c0
        if _timer(event, STEP):
            lanes = _lanes(after)
            sizes = [len(lane.members) for lane in lanes]
            k = sizes.index(max(sizes)) if max(sizes) > 0 else None
            if k is not None and lanes[k].members - {proto.robot_id}:
                a = proto.anomaly
                want = max(0.0, c0 - a.down) if after.b[k] else c0 + a.up
        if abs(c1 - want) > _TOL:
            return f"anomaly count went from {c0:g} to {c1:g} on {type(event).__name__}; its rule gives {want:g}"
        return None


MONITORS: tuple[type[Monitor], ...] = (
    EwmaSpec, NeighbourSpec, CounterSpec, TriggerSpec, GossipSpec, GossipAnomalySpec, IbsClaimSpec, IbsAnomalySpec,
)


class SpecObserver:
    """A driver observer running every applicable monitor on every robot; fresh per schedule."""

    def __init__(self) -> None:
        self.monitors: dict[int, list[Monitor]] = {}

    def __call__(self, i: int, proto, now, before, after, event, actions) -> tuple[str, str] | None:
        mons = self.monitors.get(i)
        if mons is None:
            mons = self.monitors[i] = [m(proto) for m in MONITORS if m.applies(proto)]
        first = None
        for mon in mons:  # every monitor sees every event, so none loses track after another fails
            if isinstance(event, Started):
                mon.reset(proto, now)
            try:
                reason = mon.observe(proto, now, before, after, event, actions)
            except Exception as exc:  # noqa: BLE001 - a view without the fields the rule reads
                reason = f"could not be checked: {exc!r}"
            if reason and first is None:
                first = (CHECK, f"{mon.name}: {reason}")
        return first


def observers_for(cls: type) -> Callable[[], list[Callable[..., Any]]]:
    """A factory of the observers one schedule needs (none for a protocol built on no shipped component)."""
    return lambda: [SpecObserver()] if issubclass(cls, Stack) else []
