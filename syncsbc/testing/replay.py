"""Counterexamples as JSON event lists, and replaying them.

A counterexample names the protocol class, its construction (robot id, classes, parameters) and the
events one robot handled, in order, with local times::

    {"protocol": "syncsbc.protocols.stacks:ESB", "robot": 0, "n_classes": 3, "params": {},
     "check": "...", "message": "...",
     "events": [[0.0, {"event": "started"}],
                [0.1, {"event": "prediction", "p": [0.7, 0.2, 0.1]}],
                [0.5, {"event": "timer", "name": "step"}],
                [0.5, {"event": "message", "type": "syncsbc.protocols.sync.gossip:GossipMessage",
                       "fields": {"sender": 1, "epoch": 2, "bits": [true, false, false]}}]]}

Documents written by ``syncsbc check`` also hold the whole shrunk ``schedule`` (and ``n_robots``)
that produced it. Message fields come back as tuples where JSON has lists. Replay one from the shell
with ``python -m syncsbc.testing.replay FILE``: it prints the failing robot's events and the actions
each caused, then re-runs the schedule with every check and prints the violation and the schedule
step it happens at; exit 1 when the replayed schedule still fails, 0 when it no longer does, 2 when
the file cannot be read. From Python: ``replay(doc)``. An agreement or liveness counterexample
instead names a graph, a true class, a prediction seed, the network and each robot's boot time
(``start_s``, s; all 0 when absent); ``replay_agreement(doc)`` re-runs it in the harness.
"""

from __future__ import annotations

import importlib
import json
import sys
from typing import Any

import numpy as np

from syncsbc.core.jsonable import jsonable as to_jsonable  # the project's one rule for JSON values
from syncsbc.protocols.base import Message, MessageReceived, PredictionReady, Protocol, Started, TimerFired


def qualname(obj_or_cls: Any) -> str:
    cls = obj_or_cls if isinstance(obj_or_cls, type) else type(obj_or_cls)
    return f"{cls.__module__}:{cls.__qualname__}"


def load_qualname(ref: str) -> Any:
    module, _, attr = ref.partition(":")
    obj: Any = importlib.import_module(module)
    for part in attr.split("."):
        obj = getattr(obj, part)
    return obj


def _tuples(value: Any) -> Any:
    if isinstance(value, list):
        return tuple(_tuples(v) for v in value)
    return value


def encode_event(event: Any) -> dict[str, Any]:
    if isinstance(event, Started):
        return {"event": "started"}
    if isinstance(event, PredictionReady):
        return {"event": "prediction", "p": to_jsonable(np.asarray(event.p, dtype=float))}
    if isinstance(event, TimerFired):
        return {"event": "timer", "name": event.name}
    if isinstance(event, MessageReceived):
        m = event.message
        return {"event": "message", "type": qualname(m), "fields": to_jsonable(m)}
    raise TypeError(f"cannot encode event {event!r}")


def decode_event(data: dict[str, Any]) -> Any:
    kind = data["event"]
    if kind == "started":
        return Started()
    if kind == "prediction":
        return PredictionReady(np.asarray(data["p"], dtype=float))
    if kind == "timer":
        return TimerFired(str(data["name"]))
    if kind == "message":
        cls = load_qualname(data["type"])
        if not (isinstance(cls, type) and issubclass(cls, Message)):
            raise TypeError(f"{data['type']} is not a Message")
        return MessageReceived(cls(**{k: _tuples(v) for k, v in data["fields"].items()}))
    raise ValueError(f"unknown event kind {kind!r}")


def counterexample(
    protocol_cls: type, robot: int, n_classes: int, params: dict[str, Any], events: list[tuple[float, Any]],
    check: str = "", message: str = "",
) -> dict[str, Any]:
    """The JSON document for one robot's failing event list."""
    return {
        "protocol": qualname(protocol_cls),
        "robot": int(robot),
        "n_classes": int(n_classes),
        "params": to_jsonable(params),
        "check": check,
        "message": message,
        "events": [[float(t), encode_event(e)] for t, e in events],
    }


def build(doc: dict[str, Any]) -> tuple[Protocol, list[tuple[float, Any]]]:
    """A fresh protocol instance and the decoded event list of a counterexample."""
    cls = load_qualname(doc["protocol"])
    proto = cls(int(doc["robot"]), int(doc["n_classes"]), **dict(doc.get("params") or {}))
    events = [(float(t), decode_event(e)) for t, e in doc["events"]]
    return proto, events


def replay(doc: dict[str, Any]) -> list[tuple[float, Any, list[Any]]]:
    """Run a counterexample: [(t, event, actions), ...]."""
    proto, events = build(doc)
    return [(t, e, proto.handle(t, e)) for t, e in events]


def boot_times(doc: dict[str, Any]) -> list[float]:
    """Robot i's boot time (s) in an agreement or liveness counterexample: its ``start_s``, all 0 when
    the file names none (written before the checks drew boots)."""
    n = int(doc["graph"]["n"])
    start_s = [float(t) for t in doc.get("start_s") or [0.0] * n]
    if len(start_s) != n:
        raise ValueError(f"start_s names {len(start_s)} boot times for {n} robots")
    return start_s


def replay_agreement(doc: dict[str, Any]):
    """Re-run an agreement (or liveness) counterexample; returns the harness ``Trace``."""
    from .graphs import StaticGraph
    from .harness import Harness, noisy_predictions

    cls = load_qualname(doc["protocol"])
    m, params = int(doc["n_classes"]), dict(doc.get("params") or {})
    graph = StaticGraph(int(doc["graph"]["n"]), tuple(tuple(e) for e in doc["graph"]["edges"]))
    robots = [cls(i, m, **params) for i in range(graph.n)]
    seed = int(doc["seed"])
    predictions = noisy_predictions(int(doc["true_class"]), m, margin=3.0, noise=0.3, seed=seed)
    net = {k: float(v) for k, v in (doc.get("net") or {}).items()}
    start_s = boot_times(doc)
    return Harness(robots, graph, predictions=predictions, seed=seed, start_s=start_s, **net).run(float(doc["horizon_s"]))


def replay_schedule(doc: dict[str, Any]) -> tuple[dict[str, Any], int | None]:
    """Re-run a counterexample's whole schedule with every check: ({check: Failure}, the index of the
    schedule operation at which the document's check first fails, or None when it no longer does)."""
    from .collect import first_step, run_all
    from .specs import observers_for

    cls = load_qualname(doc["protocol"])
    m, n = int(doc["n_classes"]), int(doc["n_robots"])
    params = dict(doc.get("params") or {})
    ops = [_tuples(op) for op in doc["schedule"]]

    def factory(i: int) -> Protocol:
        return cls(i, m, **params)

    failures = run_all(factory, n, m, ops, observers_for(cls)())
    step = first_step(ops, factory, n, m, str(doc.get("check", "")), observers_for(cls)())
    return failures, step


def _main(doc: dict[str, Any]) -> int:
    check = str(doc.get("check", ""))
    if "graph" in doc:
        trace = replay_agreement(doc)
        for i in range(trace.n_robots):
            print(f"robot {i}: b changes {trace.b_changes[i]}")
            print(f"{'':9}s changes {trace.s_changes[i]}")
        which = "s" if bool(getattr(load_qualname(doc["protocol"]), "SYNCHRONIZES", True)) else "b"
        final = trace.final(which)
        want = tuple(k == int(doc["true_class"]) for k in range(int(doc["n_classes"])))
        wrong = [i for i, f in enumerate(final) if f != want]
        if not wrong:
            print(f"ok: every robot ends believing class {doc['true_class']} (the {check} failure no longer happens)")
            return 0
        boots = ", ".join(f"{t:g}" for t in boot_times(doc))
        print(f"FAIL {check}: robots {wrong} do not end with {which} = class {doc['true_class']} "
              f"after {float(doc['horizon_s']):g} s (boots at [{boots}] s)")
        return 1
    print(f"{doc['protocol']} robot {doc['robot']}, {doc['n_classes']} classes: {check}")
    for t, event, actions in replay(doc):
        print(f"{t:10.4f}  {event!r}")
        for a in actions:
            print(f"{'':12}-> {a!r}")
    if "schedule" not in doc:
        print("(this file holds no schedule: only the robot's events were replayed, no check was run)")
        return 0
    failures, step = replay_schedule(doc)
    if step is None or check not in failures:
        others = ", ".join(sorted(failures))
        print(f"ok: the schedule no longer fails {check}" + (f" (it fails {others})" if others else ""))
        return 1 if failures else 0
    f = failures[check]
    ops = doc["schedule"]
    where = f"at schedule step {step} of {len(ops)}: {ops[step]}" if step < len(ops) else \
        f"at the end of the schedule ({len(ops)} steps), when each robot's events are replayed"
    local = f", local t={f.events[-1][0]:g} s, event {len(f.events) - 1} ({type(f.events[-1][1]).__name__})" if f.events else ""
    print(f"FAIL {check}: robot {f.robot}: {f.message}")
    print(f"  {where}{local}")
    for name in sorted(set(failures) - {check}):
        print(f"FAIL {name}: robot {failures[name].robot}: {failures[name].message}")
    return 1


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m syncsbc.testing.replay COUNTEREXAMPLE.json", file=sys.stderr)
        return 2
    try:
        with open(args[0], encoding="utf-8") as f:
            doc = json.load(f)
        load_qualname(doc["protocol"])
        if "graph" in doc:
            boot_times(doc)
    except (OSError, ValueError, KeyError, TypeError, ImportError, AttributeError) as exc:
        print(f"error: {args[0]}: cannot load the counterexample: {exc}", file=sys.stderr)
        return 2
    return _main(doc)


if __name__ == "__main__":
    raise SystemExit(main())
