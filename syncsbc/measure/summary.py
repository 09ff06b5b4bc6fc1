"""summary.json as typed blocks: one class per block, one serializer, one loader, one JSON Schema.

:class:`Summary` is the whole file; its blocks are :class:`SegmentBlock` (one per behavior segment),
:class:`Switch`, :class:`MessagesBlock` (counts, drops by reason, duplicates, bytes, rates, latency and
the same per message kind), :class:`SyncBlock` (the first segment's :class:`SyncSegment` at the top,
every segment's under ``segments``; each with the authors' measurement as :class:`AuthorsSync`),
:class:`GroupsBlock` and :class:`RobotFault`. Field order is the
key order of the file. Times are seconds, distances metres; None is written as ``null``.

* ``summary.to_json()`` -> the JSON object (plain types, NaN as None); :func:`dumps` -> the file's text.
* ``Summary.from_json(obj)`` reads one back (a run directory, a results-store record). Fields a file
  lacks take their defaults, so hand-made or older run directories load; a value of the wrong type is a
  UserError naming the field.
* :func:`json_schema` is the published schema (``syncsbc results schema``, docs/results.md).

The protocol blocks (``protocol``, ``messages``, ``sync``, ``groups``) exist only when the run had
protocol stacks; ``robot_faults`` only when some robot crashed or restarted.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from typing import Any, ClassVar, TypeVar

from ..core.jsonable import jsonable
from ..errors import UserError

B = TypeVar("B")


def _omit() -> Any:
    """A field left out of the file while it is None."""
    return field(default=None, metadata={"omit_none": True})


class _Block:
    """Serialization shared by every block: fields in order, None-valued ``_omit`` fields left out."""

    #: Fields syncsbc always writes (the schema's ``required``); the loader still accepts them missing.
    REQUIRED: ClassVar[tuple[str, ...]] = ()

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            if value is None and f.metadata.get("omit_none"):
                continue
            out[f.name] = _to_json(value)
        return out


def _to_json(value: Any) -> Any:
    if isinstance(value, _Block):
        return value.to_json()
    if isinstance(value, (list, tuple)):
        return [_to_json(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _to_json(v) for k, v in value.items()}
    return jsonable(value)


# ---- run facts --------------------------------------------------------------------------------------

@dataclass
class SegmentBlock(_Block):
    """A stretch of the behavior schedule: from the first robot entering ``step`` to the next step."""

    REQUIRED = ("behavior", "controller", "start_s", "end_s", "t_gt_s")

    behavior: str | None = None
    controller: str | None = None
    step: int | None = None
    start_s: float = 0.0
    end_s: float | None = None
    t_gt_s: float | None = None  #: when the segment's metrics entered their bands (None: never)


@dataclass
class Switch(_Block):
    """A robot switching its controller to schedule step ``step`` at ``time_s``."""

    REQUIRED = ("time_s", "robot", "step")

    time_s: float = 0.0
    robot: int = 0
    step: int = 0


@dataclass
class RobotFault(_Block):
    """A crash or restart of one robot."""

    REQUIRED = ("time_s", "robot", "event")

    time_s: float = 0.0
    robot: int = 0
    event: str = ""  #: "crash" or "restart"


# ---- messages ---------------------------------------------------------------------------------------

@dataclass
class Duplicates(_Block):
    """Duplicated copies (made by the medium's duplication model), delivered and dropped."""

    REQUIRED = ("delivered", "dropped")

    delivered: int = 0
    dropped: int = 0


@dataclass
class Bytes(_Block):
    """Bytes sent (once per broadcast) and delivered (once per delivered copy)."""

    REQUIRED = ("sent", "delivered")

    sent: int = 0
    delivered: int = 0


@dataclass
class Rates(_Block):
    """Messages per robot per second of simulated time (None for a zero-length run)."""

    REQUIRED = ("sent", "delivered")

    sent: float | None = None
    delivered: float | None = None


@dataclass
class Latency(_Block):
    """Delivery latency of the original delivered copies, seconds."""

    REQUIRED = ("p50", "p95", "p99", "mean", "max")

    p50: float = 0.0
    p95: float = 0.0
    p99: float = 0.0
    mean: float = 0.0
    max: float = 0.0


@dataclass
class MessageStats(_Block):
    """Counts of one set of messages: broadcasts sent, (message, receiver) copies, their fate."""

    REQUIRED = ("sent", "copies", "delivered", "dropped", "dropped_total", "delivery_ratio", "duplicates",
                "bytes", "per_robot_per_s", "latency_s")

    sent: int = 0
    copies: int = 0
    delivered: int = 0
    dropped: dict[str, int] = field(default_factory=dict)  #: reason -> original copies dropped for it
    dropped_total: int = 0
    delivery_ratio: float | None = None  #: delivered / copies (None without copies)
    duplicates: Duplicates = field(default_factory=Duplicates)
    bytes: Bytes = field(default_factory=Bytes)
    per_robot_per_s: Rates = field(default_factory=Rates)
    latency_s: Latency | None = None  #: None when nothing was delivered


@dataclass
class MessagesBlock(MessageStats):
    """summary.json's ``messages``: the totals, and the same per message kind."""

    REQUIRED = MessageStats.REQUIRED + ("by_kind",)

    by_kind: dict[str, MessageStats] = field(default_factory=dict)


# ---- synchronization --------------------------------------------------------------------------------

@dataclass
class AuthorsSync(_Block):
    """Synchronization of a segment by the authors' measurement rules (measure/sync.py
    ``authors_metrics``), beside ours: t* is each robot's *latest* conclusion on the true class (the
    start of its last stretch holding it, if it still holds it at the segment's end; None otherwise),
    robots without one are dropped, Delta is max - min over the rest, and messages count per robot only
    while that robot does not hold its conclusion."""

    REQUIRED = ("t_star", "concluded", "delta_s")

    t_star: list[float | None] = field(default_factory=list)  #: latest conclusion per robot, s (None: dropped)
    concluded: int = 0  #: robots holding the true class at the segment's end
    delta_s: float | None = None  #: max t* - min t* over those robots, s (None: no robot left)
    messages_until_concluded: dict[str, int] | None = None  #: kind -> messages a robot sent before it concluded


@dataclass
class SyncSegment(_Block):
    """Synchronization of one behavior segment (measure/sync.py). A segment without t_GT, or of a
    behavior the classifier does not know, is *unmeasured*: only behavior, start_s, t_gt_s (None),
    concluded (0), n_robots and delta_s (None) are written. Per-robot lists are in robot order, None
    where a robot never got there."""

    REQUIRED = ("behavior", "start_s", "n_robots", "concluded", "delta_s")

    behavior: str | None = None
    start_s: float = 0.0
    n_robots: int = 0
    true_class: int | None = None
    t_gt_s: float | None = None
    t_end: float | None = None  #: end of observation (the segment's end), s; None: unmeasured
    t_b: list[float | None] | None = None  #: first correct internal belief per robot
    t_star: list[float | None] | None = None  #: first correct synchronized belief at or after t_GT
    concluded: int = 0
    delta_s: float | None = None  #: max t* - min t* (robots never concluded at t_end); None: no robot concluded
    delta_censored: bool | None = None
    convergence_s: float | None = None
    formation_delay_s: list[float | None] | None = None  #: t_b - t_GT per robot
    swarm_formation_delay_s: float | None = None
    false_positives: int | None = None
    sync_false_positives: int | None = None
    wrong_sync: int | None = None
    messages_total: dict[str, int] | None = None  #: kind -> messages sent in the segment
    messages_until_convergence: dict[str, int] | None = None
    bytes_total: int | None = None
    bytes_until_convergence: int | None = None
    authors: AuthorsSync | None = None  #: the same segment by the authors' measurement rules

    @property
    def measured(self) -> bool:
        return self.t_end is not None

    @classmethod
    def unmeasured(cls, behavior: str | None, start_s: float, n_robots: int) -> "SyncSegment":
        return cls(behavior=behavior, start_s=start_s, n_robots=n_robots)

    @classmethod
    def of(cls, behavior: str | None, start_s: float, metrics: Any) -> "SyncSegment":
        """From a :class:`syncsbc.measure.sync.SyncMetrics`."""
        d = metrics.to_dict()
        d["t_gt_s"] = d.pop("t_gt")
        return cls(behavior=behavior, start_s=start_s, **d)

    def _fields_json(self) -> dict[str, Any]:
        if not self.measured:
            return {"behavior": self.behavior, "start_s": jsonable(self.start_s), "t_gt_s": None,
                    "concluded": int(self.concluded), "n_robots": int(self.n_robots), "delta_s": jsonable(self.delta_s)}
        return {f.name: _to_json(getattr(self, f.name)) for f in dataclasses.fields(self)}

    def to_json(self) -> dict[str, Any]:
        return self._fields_json()


@dataclass
class SyncBlock(SyncSegment):
    """summary.json's ``sync``: the first segment's fields at the top, every segment under ``segments``."""

    REQUIRED = SyncSegment.REQUIRED + ("segments",)

    segments: list[SyncSegment] = field(default_factory=list)

    @classmethod
    def of_segments(cls, segments: list[SyncSegment]) -> "SyncBlock":
        first = segments[0]
        return cls(**{f.name: getattr(first, f.name) for f in dataclasses.fields(SyncSegment)}, segments=list(segments))

    def to_json(self) -> dict[str, Any]:
        return {**self._fields_json(), "segments": [s.to_json() for s in self.segments]}


# ---- radio groups -----------------------------------------------------------------------------------

@dataclass
class GroupsBlock(_Block):
    """Connected components of the radio graph at the nominal radius, over the samples from ``since_s``
    (t_GT; 0 when the run has none). Statistics are None without samples."""

    REQUIRED = ("radius_m", "since_s", "samples", "mean", "max", "final", "split_fraction")

    radius_m: float = 0.0
    since_s: float = 0.0
    samples: int = 0
    mean: float | None = None
    max: int | None = None
    final: int | None = None
    split_fraction: float | None = None  #: fraction of samples with more than one group


# ---- wall time --------------------------------------------------------------------------------------

@dataclass
class WallBlock(_Block):
    """Where the run's wall time went, s (the machine's, not deterministic; left out of byte-identity
    fingerprints like ``wall_time_s``)."""

    REQUIRED = ("startup_s", "loop_s", "end_s")

    startup_s: float = 0.0  #: building the run: kernel, on-board pipeline, torch import and model load (first use)
    loop_s: float = 0.0  #: the simulation loop (= wall_time_s)
    end_s: float = 0.0  #: after the loop: streamed files closed, the on-board part's files and summary blocks


# ---- the file ---------------------------------------------------------------------------------------

@dataclass
class Summary(_Block):
    """summary.json. ``behavior``/``controller``/``t_gt_s`` are the first segment's."""

    REQUIRED = ("seed", "robots", "duration_s", "wall_time_s", "real_time_factor", "t_gt_s", "segments")

    name: str | None = None
    seed: int | None = None
    robots: int | None = None
    duration_s: float | None = None
    wall_time_s: float | None = None  #: the machine's time for the run (not deterministic)
    real_time_factor: float | None = None  #: duration_s / wall_time_s
    behavior: str | None = None
    controller: str | None = None
    t_gt_s: float | None = None
    arena_w_m: float | None = None
    arena_h_m: float | None = None
    segments: list[SegmentBlock] = field(default_factory=list)
    switches: list[Switch] = field(default_factory=list)
    protocol: str | None = _omit()  #: the stack's name
    messages: MessagesBlock | None = _omit()
    sync: SyncBlock | None = _omit()
    groups: GroupsBlock | None = _omit()
    robot_faults: list[RobotFault] | None = _omit()
    #: conditions outside the classifier's training ranges (syncsbc.learn.card), when there are any
    out_of_distribution: list[str] | None = _omit()
    wall_s: WallBlock | None = _omit()

    def sync_segments(self) -> list[SyncSegment]:
        """Every segment's sync block (the top-level one when a file lists none); [] without a sync block."""
        if self.sync is None:
            return []
        return list(self.sync.segments) or [self.sync]

    @classmethod
    def from_json(cls, data: Any, source: str | None = None) -> "Summary":
        """A summary from its JSON object (UserError naming the field when a value has the wrong type)."""
        if not isinstance(data, dict):
            raise UserError("expected a JSON object", source=source)
        return load(cls, _legacy(data), source)

    def dumps(self) -> str:
        """The text of summary.json."""
        return dumps(self)


def dumps(summary: Summary) -> str:
    """summary.json's text: the JSON object indented by 2, with a final newline."""
    return json.dumps(summary.to_json(), indent=2) + "\n"


def _legacy(data: dict[str, Any]) -> dict[str, Any]:
    """Accept the key files written before t_GT was ``t_gt_s`` everywhere used in measured sync blocks
    (``t_gt``), so older run directories and results stores still load."""
    sync = data.get("sync")
    if not isinstance(sync, dict):
        return data

    def fix(block: Any) -> Any:
        if isinstance(block, dict) and "t_gt" in block and "t_gt_s" not in block:
            block = {("t_gt_s" if k == "t_gt" else k): v for k, v in block.items()}
        return block

    sync = fix(sync)
    if isinstance(sync.get("segments"), list):
        sync = {**sync, "segments": [fix(s) for s in sync["segments"]]}
    return {**data, "sync": sync}


_ADAPTERS: dict[type, Any] = {}


def _adapter(cls: type = None):  # type: ignore[assignment]
    cls = Summary if cls is None else cls
    if cls not in _ADAPTERS:
        from pydantic import TypeAdapter

        _ADAPTERS[cls] = TypeAdapter(cls)
    return _ADAPTERS[cls]


def load(cls: type[B], data: Any, source: str | None = None) -> B:
    """A block of type ``cls`` from its JSON object: missing fields take their defaults, unknown keys are
    ignored, a value of the wrong type is a UserError naming the field."""
    from pydantic import ValidationError

    try:
        return _adapter(cls).validate_python(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "(top level)"
        raise UserError(f"{where}: {first['msg']}", source=source) from None


_CLASSES = (Summary, SegmentBlock, Switch, RobotFault, Duplicates, Bytes, Rates, Latency, MessageStats,
            MessagesBlock, AuthorsSync, SyncSegment, SyncBlock, GroupsBlock, WallBlock)


def json_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of summary.json: every block, its units in the descriptions, and
    the fields syncsbc always writes as ``required``."""
    schema = _adapter().json_schema()
    by_title = {c.__name__: c for c in _CLASSES}
    for node in [schema, *schema.get("$defs", {}).values()]:
        cls = by_title.get(node.get("title"))
        if cls is None:
            continue
        node["description"] = " ".join((cls.__doc__ or "").split())
        node["required"] = list(cls.REQUIRED)
        for name, prop in node.get("properties", {}).items():
            prop.pop("default", None)
            if name == "t_gt_s" and cls in (SyncSegment, SyncBlock):
                prop["description"] = "t_GT of the segment, s (None: unmeasured)"
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "syncsbc summary.json"
    return schema
