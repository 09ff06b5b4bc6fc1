"""The bounds of every numeric scenario field, in one table, checked after the models validate.

A field's bounds are what its pydantic ``Field`` declares (``ge``/``gt``/``le``/``lt``) tightened by
:data:`LIMITS` (closed intervals). Every number is finite (``Section`` refuses ``.inf`` and ``.nan``); where
"no limit" means something a field takes ``null``. Upper bounds on rates and lower bounds on periods
keep a run's event count finite and estimable (``syncsbc.scenario.budget``). ``docs/scenarios.md``
lists every bound; its table is generated here (``syncsbc scenario bounds`` prints it, :func:`write_docs`
rewrites the doc) and a test fails when it drifts.

Keys are ``Class.field``; for the ``protocol`` section, whose models are generated from the protocols'
own parameters, the key is the field name alone (``protocol.*.NAME``) so the table holds wherever a
parameter sits in that section.
"""

from __future__ import annotations

import functools
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

import annotated_types as at
from pydantic import BaseModel

DAY_S = 86_400.0
#: Longest time any time field may take, seconds (ten days of simulated time).
MAX_TIME_S = 10 * DAY_S
#: Highest rate any rate field may take, Hz.
MAX_RATE_HZ = 1000.0

#: Closed intervals [low, high] that tighten (or complete) the bounds a field declares; None: keep the declared one.
LIMITS: dict[str, tuple[float | None, float | None]] = {
    "Scenario.seed": (None, 2**63 - 1),
    "Scenario.duration_s": (None, DAY_S),
    "ArenaConfig.width_m": (None, 1000.0),
    "ArenaConfig.height_m": (None, 1000.0),
    "ArenaConfig.wall_thickness_m": (None, 1.0),
    "RobotsConfig.radius_m": (None, 10.0),
    "RobotsConfig.mass_kg": (None, 1000.0),
    "RobotsConfig.wheel_radius_m": (None, 1.0),
    "RobotsConfig.wheel_track_m": (None, 10.0),
    "RobotsConfig.max_speed_mps": (None, 100.0),
    "RobotsConfig.max_omega_radps": (None, 1000.0),
    "RobotsConfig.max_force_n": (None, 1e5),
    "RobotsConfig.max_torque_nm": (None, 1e4),
    "GridPlacement.dx_m": (None, 1000.0),
    "GridPlacement.dy_m": (None, 1000.0),
    "GridPlacement.columns": (None, 100_000),
    "RandomPlacement.clearance_m": (None, 100.0),
    "RandomPlacement.max_tries": (None, 1_000_000),
    "Pose.x_m": (0.0, 1e6),
    "Pose.y_m": (0.0, 1e6),
    "Pose.theta_rad": (-1000.0, 1000.0),
    "ActuationNoise.linear_std_mps": (None, 100.0),
    "ActuationNoise.angular_std_radps": (None, 1000.0),
    "PhysicsConfig.dt_s": (1e-4, None),
    "PhysicsConfig.iterations": (None, 1000),
    "SensorConfig.range_m": (None, 100.0),
    "SensorConfig.rate_hz": (None, MAX_RATE_HZ),
    "SensorConfig.noise_frac": (None, 10.0),
    "SensorConfig.quantum_m": (None, 10.0),
    "ControlConfig.rate_hz": (None, MAX_RATE_HZ),
    "ControlConfig.boot_jitter_s": (None, 3600.0),
    "ControllerSpec.v_f_mps": (-100.0, 100.0),
    "ControllerSpec.omega_f_radps": (-1000.0, 1000.0),
    "ControllerSpec.v_t_mps": (-100.0, 100.0),
    "ControllerSpec.omega_t_radps": (-1000.0, 1000.0),
    "SwitchCondition.time_s": (None, MAX_TIME_S),
    "SwitchCondition.delay_s": (None, MAX_TIME_S),
    "DetectionConfig.threshold_m": (None, 100.0),
    "DetectionConfig.multiplier": (None, 100.0),
    "RobotOverride.from_s": (None, MAX_TIME_S),
    "MetricsConfig.rate_hz": (None, MAX_RATE_HZ),
    "MetricsConfig.hold_s": (None, DAY_S),
    "OutputConfig.robots_rate_hz": (None, MAX_RATE_HZ),
    "ClassifierConfig.window": (None, 100_000),
    "ClassifierConfig.stride": (None, 100_000),
    "ClassifierConfig.max_batch": (None, 65_536),
    "OracleConfig.confusion": (0.0, 1.0),
    "NetworkConfig.radius_m": (None, 1000.0),
    "RobotRange.radius_m": (None, 1000.0),
    "NetworkConfig.delivery_margin_m": (None, 1000.0),
    "ConstantLatency.delay_s": (None, 3600.0),
    "UniformLatency.low_s": (None, 3600.0),
    "UniformLatency.high_s": (None, 3600.0),
    "ExponentialLatency.min_s": (None, 3600.0),
    "ExponentialLatency.mean_s": (None, 3600.0),
    "LognormalLatency.min_s": (None, 3600.0),
    "LognormalLatency.mean_s": (None, 3600.0),
    "PerLinkLatency.base_low_s": (None, 3600.0),
    "PerLinkLatency.base_high_s": (None, 3600.0),
    "PerLinkLatency.jitter_mean_s": (None, 3600.0),
    "LogisticLoss.d50_m": (None, 1000.0),
    "LogisticLoss.width_m": (None, 1000.0),
    "LogDistanceLoss.d50_m": (None, 1000.0),
    "LogDistanceLoss.shadowing_std_db": (None, 100.0),
    "CapacityConfig.bitrate_bps": (1.0, 1e12),
    "CapacityConfig.queue_limit": (None, 1_000_000),
    "PartitionFault.start_s": (None, MAX_TIME_S),
    "PartitionFault.duration_s": (None, MAX_TIME_S),
    "BlackoutFault.start_s": (None, MAX_TIME_S),
    "BlackoutFault.duration_s": (None, MAX_TIME_S),
    "IsolateFault.start_s": (None, MAX_TIME_S),
    "IsolateFault.duration_s": (None, MAX_TIME_S),
    "CrashFault.at_s": (None, MAX_TIME_S),
    "CrashFault.restart_after_s": (None, MAX_TIME_S),
    "ClocksConfig.offset_std_s": (None, 3600.0),
    "ClockSpec.offset_s": (-MAX_TIME_S, MAX_TIME_S),
}

#: Robot indices: bounded by ``robots.count`` and checked against it where the section is cross-checked
#: (``check_network``, ``check_faults``, overrides), which names the robots that do not exist.
ROBOT_INDICES = {"RobotOverride.robots", "RobotRange.robots", "PartitionFault.groups", "BlackoutFault.robots", "ClockSpec.robot"}
ROBOT_INDEX_BOUND = "[0, robots.count - 1]"

#: The protocol section's parameters by name (see the module doc); times in seconds, probabilities in [0, 1].
PROTOCOL_LIMITS: dict[str, tuple[float | None, float | None]] = {
    "step_s": (1e-3, 3600.0),
    "neighbour_ttl_s": (None, MAX_TIME_S),
    "alpha_start": (None, None),
    "alpha_end": (None, None),
    "ramp_steps": (None, 10_000_000),
    "sigma": (None, 1e6),
    "min_interval_s": (None, 3600.0),
    "tau": (0.0, 1.0),
    "rho": (None, 1e6),
    "hyst": (None, 1_000_000),
    "tau_off": (0.0, 1.0),
    "rho_off": (None, 1e6),
    "on": (0.0, 1.0),
    "off": (0.0, 1.0),
    "max_d": (None, 1e6),
    "off_d": (None, 1e6),
    "roll_s": (1e-3, 3600.0),
    "merge_s": (1e-3, 3600.0),
    "check_s": (1e-3, 3600.0),
    "quiet_s": (None, MAX_TIME_S),
    "stable_s": (None, MAX_TIME_S),
    "settle_s": (None, MAX_TIME_S),
    "lease_s": (None, MAX_TIME_S),
    "forward_s": (None, MAX_TIME_S),
    "min_neighbours": (None, 100_000),
    "up": (None, 1e6),
    "down": (None, 1e6),
    "half": (None, 1e6),
}


@dataclass(frozen=True)
class Bound:
    """One field's interval: ``low``/``high`` (None: unbounded), each closed unless ``*_open``."""

    low: float | None
    high: float | None
    low_open: bool = False
    high_open: bool = False

    def admits(self, value: float) -> bool:
        if self.low is not None and (value < self.low or (self.low_open and value == self.low)):
            return False
        if self.high is not None and (value > self.high or (self.high_open and value == self.high)):
            return False
        return True

    def text(self) -> str:
        lo = "-inf" if self.low is None else _num(self.low)
        hi = "inf" if self.high is None else _num(self.high)
        return f"{'(' if self.low_open or self.low is None else '['}{lo}, {hi}{')' if self.high_open or self.high is None else ']'}"


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e16 else f"{x:g}"


def _declared(field: Any) -> Bound:
    low = high = None
    low_open = high_open = False
    for m in field.metadata:
        if isinstance(m, at.Ge):
            low, low_open = float(m.ge), False
        elif isinstance(m, at.Gt):
            low, low_open = float(m.gt), True
        elif isinstance(m, at.Le):
            high, high_open = float(m.le), False
        elif isinstance(m, at.Lt):
            high, high_open = float(m.lt), True
    return Bound(low, high, low_open, high_open)


@functools.lru_cache(maxsize=None)
def bound_of(cls: type[BaseModel], name: str, in_protocol: bool) -> Bound:
    """The effective bound of ``cls.name``: declared, tightened by the table."""
    b = _declared(cls.model_fields[name])
    extra = LIMITS.get(f"{cls.__name__}.{name}")
    if extra is None and in_protocol:
        extra = PROTOCOL_LIMITS.get(name)
    if extra is None:
        return b
    low, high, low_open, high_open = b.low, b.high, b.low_open, b.high_open
    if extra[0] is not None and (low is None or extra[0] >= low):
        low, low_open = float(extra[0]), bool(low_open and extra[0] == low)
    if extra[1] is not None and (high is None or extra[1] <= high):
        high, high_open = float(extra[1]), bool(high_open and extra[1] == high)
    return Bound(low, high, low_open, high_open)


def _numbers(value: Any) -> Iterator[tuple[str, float]]:
    """(suffix, number) for a number or the numbers inside lists of them."""
    if isinstance(value, bool):
        return
    if isinstance(value, (int, float)):
        yield "", value
    elif isinstance(value, (list, tuple)):
        for i, item in enumerate(value):
            for suffix, number in _numbers(item):
                yield f".{i}{suffix}", number


def check_limits(model: BaseModel, path: str = "", in_protocol: bool = False) -> None:
    """Raise ValueError ``'field.path: V is outside [low, high]'`` for the first number out of its bound."""
    cls = type(model)
    for name in cls.model_fields:
        value = getattr(model, name)
        where = f"{path}{name}"
        inside = in_protocol or where == "protocol"
        if isinstance(value, BaseModel):
            check_limits(value, where + ".", inside)
            continue
        if isinstance(value, list) and value and isinstance(value[0], BaseModel):
            for i, item in enumerate(value):
                check_limits(item, f"{where}.{i}.", inside)
            continue
        if f"{cls.__name__}.{name}" in ROBOT_INDICES:
            continue
        bound = None
        for suffix, number in _numbers(value):
            bound = bound or bound_of(cls, name, inside)
            if not bound.admits(number):
                raise ValueError(f"{where}{suffix}: {number:g} is outside {bound.text()}")


# --------------------------------------------------------------------------- the table in the docs


def _submodels(annotation: Any) -> list[type[BaseModel]]:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return [m for arg in typing.get_args(annotation) for m in _submodels(arg)]


def _is_numeric(annotation: Any) -> bool:
    if annotation in (int, float):
        return True
    return any(_is_numeric(a) for a in typing.get_args(annotation))


def _kind(annotation: Any) -> str:
    text = str(annotation).replace("<class '", "").replace("'>", "").replace("typing.", "")
    return text.replace("NoneType", "null").replace(" | ", " or ")


def rows(cls: type[BaseModel] | None = None, path: str = "", in_protocol: bool = False) -> Iterator[tuple[str, str, str, str]]:
    """(field path, type, default, bound) for every numeric field, in declaration order."""
    if cls is None:
        from .model import Scenario

        cls = Scenario
    for name, field in cls.model_fields.items():
        where = f"{path}{name}"
        inside = in_protocol or where == "protocol"
        subs = _submodels(field.annotation)
        if subs:
            for sub in subs:
                tag = sub.model_fields.get("kind") or sub.model_fields.get("model")
                label = f"{where}[{tag.default}]" if tag is not None and len(subs) > 1 else where
                is_list = typing.get_origin(field.annotation) is list
                yield from rows(sub, f"{label}{'.N' if is_list else ''}.", inside)
            continue
        if _is_numeric(field.annotation):
            default = "required" if field.is_required() else repr(field.get_default(call_default_factory=True))
            bound = ROBOT_INDEX_BOUND if f"{cls.__name__}.{name}" in ROBOT_INDICES else bound_of(cls, name, inside).text()
            yield where, _kind(field.annotation), default.replace("None", "null"), bound


def markdown() -> str:
    """The bounds table of docs/scenarios.md."""
    lines = ["| field | type | default | bounds |", "|---|---|---|---|"]
    seen: set[str] = set()
    for where, kind, default, bound in rows():
        if where in seen:
            continue
        seen.add(where)
        lines.append(f"| `{where}` | {kind} | {default} | {bound} |")
    return "\n".join(lines) + "\n"


BEGIN = "<!-- bounds: generated from the schema by syncsbc.scenario.limits.write_docs(); do not edit -->\n"
END = "<!-- end of bounds -->\n"


def render_into(text: str) -> str:
    """``text`` (docs/scenarios.md) with its bounds table replaced by the current one."""
    if BEGIN not in text or END not in text:
        raise ValueError("docs/scenarios.md lacks the bounds markers")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return head + BEGIN + markdown() + END + tail


def write_docs(path: str | Path | None = None) -> Path:
    """Rewrite the bounds table in docs/scenarios.md (the repository's, by default)."""
    doc = Path(path) if path is not None else Path(__file__).resolve().parents[2] / "docs" / "scenarios.md"
    doc.write_text(render_into(doc.read_text(encoding="utf-8")), encoding="utf-8")
    return doc
