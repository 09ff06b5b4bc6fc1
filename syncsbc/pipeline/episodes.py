"""Episode generation (``syncsbc datagen``): controller rollouts turned into a labelled ToF dataset.

For each controller (a known one, or a seeded variant of it), swarm size and seed, one episode is
simulated. Its stabilized part starts at ``max(t_GT + settle_s, min_start_s)``, t_GT being the ground-truth
convergence time of the controller's behavior; each robot's ToF readings from then on form one stream,
labelled with the behavior, which :func:`~syncsbc.learn.dataset.from_streams` splits 70/15/15.

A variant multiplies each of the four parameters (V_f, a_f, V_t, a_t) by ``1 + variant_scale * N(0, 1)``
from a Generator seeded by (``variant_seed``, controller, variant number), keeping signs and the HeRo
limits. A variant is kept only if its episodes reach t_GT of the parent's behavior (checked per episode).
Episodes that never reach t_GT are skipped, or with ``unconverged="keep"`` used from ``min_start_s``.

Conditions a scenario may change can be drawn per episode, each from its own named seeded stream
(``RandomStreams(condition_seed)``, keyed by the episode's size slot, seed, controller and variant): the
arena width (uniform in ``arena_width_m``, metres) and aspect ratio width / height (uniform in ``aspect``),
the swarm size (an integer uniform in ``robot_range``, inclusive, instead of the ``robots`` list), the
placement (``grid``, ``random`` or ``both``: either with probability 1/2; a grid that does not fit the drawn
arena becomes random) and the sensor noise (``noise_frac`` uniform in ``noise_frac``). With none of them
set, episodes are those of the base scenario. Every episode and stream record carries its condition
(``arena_w_m``, ``arena_h_m``, ``placement``, ``noise_frac``, ``n_robots``) and the manifest the spans
the kept episodes cover (``conditions``, :func:`~syncsbc.learn.card.conditions_of`).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from typing import Any, Callable, Literal

import numpy as np

from ..core.controllers import KNOWN_CONTROLLERS, ControllerParams, known_id
from ..core.rng import RandomStreams
from ..errors import UserError
from ..learn.card import conditions_of
from ..learn.dataset import Dataset, from_streams
from ..learn.provenance import code_version
from ..scenario.classifier import DEFAULT_STRIDE, DEFAULT_WINDOW

#: HeRo firmware limits the variants are clipped to: linear m/s, angular rad/s.
MAX_SPEED_MPS = 0.20
MAX_OMEGA_RADPS = 8.0
#: Override applied first to every episode (``--set`` may change it).
PHYSICS_ONLY = "protocol.stack=none"
PLACEMENTS = ("scenario", "grid", "random", "both")
#: What an episode's condition records (besides ``n_robots``): arena sides (metres), placement kind, noise.
CONDITION_KEYS = ("arena_w_m", "arena_h_m", "placement", "noise_frac")


@dataclass
class DatagenConfig:
    """What to simulate. Times in seconds; ``variant_scale`` is a relative perturbation (dimensionless)."""

    controllers: list[str] = field(default_factory=lambda: list(KNOWN_CONTROLLERS))
    seeds: list[int] = field(default_factory=lambda: [0, 1, 2])
    robots: list[int] = field(default_factory=lambda: [8])
    duration_s: float = 300.0
    variants: int = 0
    variant_scale: float = 0.1
    variant_seed: int = 0
    settle_s: float = 0.0
    min_start_s: float = 20.0
    unconverged: Literal["skip", "keep"] = "skip"
    scenario: str | None = None
    overrides: list[str] = field(default_factory=list)
    window: int = DEFAULT_WINDOW
    stride: int = DEFAULT_STRIDE
    #: drawn per episode when set (module doc): arena width, metres; aspect, width / height
    arena_width_m: tuple[float, float] | None = None
    aspect: tuple[float, float] | None = None
    robot_range: tuple[int, int] | None = None  #: swarm size, inclusive; replaces ``robots``
    placement: Literal["scenario", "grid", "random", "both"] = "scenario"
    noise_frac: tuple[float, float] | None = None  #: sensor.noise_frac (dimensionless)
    condition_seed: int = 0

    def __post_init__(self) -> None:
        bad = [c for c in self.controllers if known_id(c) is None]
        if bad or not self.controllers:
            raise UserError(f"unknown controller(s) {bad}; known: {', '.join(KNOWN_CONTROLLERS)}", source="--controllers")
        self.controllers = [known_id(c) for c in self.controllers]
        for name, span, positive in (("--arena-width", self.arena_width_m, True), ("--aspect", self.aspect, True),
                                     ("--robots", self.robot_range, True), ("--noise", self.noise_frac, False)):
            if span is not None and (len(span) != 2 or not ((0 < span[0]) if positive else (0 <= span[0]))
                                     or span[0] > span[1]):
                raise UserError(f"range {tuple(span)} must be LOW:HIGH with {'0 <' if positive else '0 <='} LOW "
                                "<= HIGH", source=name)
        if self.robot_range is not None:
            self.robot_range = (int(self.robot_range[0]), int(self.robot_range[1]))
            self.robots = []
        if self.arena_width_m is not None:
            self.arena_width_m = (float(self.arena_width_m[0]), float(self.arena_width_m[1]))
        if self.aspect is not None:
            self.aspect = (float(self.aspect[0]), float(self.aspect[1]))
        if self.noise_frac is not None:
            self.noise_frac = (float(self.noise_frac[0]), float(self.noise_frac[1]))
        if self.placement not in PLACEMENTS:
            raise UserError(f"placement must be one of {', '.join(PLACEMENTS)}, not {self.placement!r}",
                            source="--placement")
        if not self.seeds or not (self.robots or self.robot_range):
            raise UserError("give at least one seed and one swarm size", source="datagen")
        if self.unconverged not in ("skip", "keep"):
            raise UserError(f"unconverged must be 'skip' or 'keep', not {self.unconverged!r}", source="--unconverged")
        if self.duration_s <= self.min_start_s:
            raise UserError(f"duration {self.duration_s} s leaves nothing after --min-start {self.min_start_s} s",
                            source="--duration")

    def size_slots(self) -> list[int | None]:
        """The swarm sizes episodes loop over: the ``robots`` list, or one slot (None) drawn per episode."""
        return [None] if self.robot_range is not None else list(self.robots)

    def episode_count(self) -> int:
        return len(self.controllers) * (1 + self.variants) * len(self.seeds) * len(self.size_slots())

    def draws(self) -> bool:
        """Whether any condition is drawn per episode."""
        return (self.arena_width_m, self.aspect, self.robot_range, self.noise_frac) != (None,) * 4 \
            or self.placement != "scenario"


@dataclass(frozen=True)
class Condition:
    """One episode's drawn condition: the scenario overrides it adds and what they set (None: the base's)."""

    n_robots: int
    overrides: tuple[str, ...] = ()
    placement: str | None = None


def draw_condition(cfg: DatagenConfig, slot: int, size: int | None, seed: int, controller: str,
                   variant_index: int) -> Condition:
    """The condition of one episode (module doc); its streams are independent per quantity, so a range
    added or removed never shifts another quantity's draws."""
    streams = RandomStreams(cfg.condition_seed)
    key = (slot, seed, list(KNOWN_CONTROLLERS).index(controller), variant_index)

    def uniform(name: str, span: tuple[float, float], digits: int) -> float:
        return round(float(streams.generator(f"datagen/{name}", *key).uniform(span[0], span[1])), digits)

    n = size if size is not None else int(streams.generator("datagen/robots", *key).integers(
        cfg.robot_range[0], cfg.robot_range[1] + 1))
    out: list[str] = []
    if cfg.arena_width_m is not None or cfg.aspect is not None:
        from ..scenario import load_scenario

        base = load_scenario(cfg.scenario, overrides=[PHYSICS_ONLY, *cfg.overrides]).arena
        w = uniform("arena_width", cfg.arena_width_m, 3) if cfg.arena_width_m else base.width_m
        aspect = uniform("aspect", cfg.aspect, 3) if cfg.aspect else base.width_m / base.height_m
        out += [f"arena.width_m={w}", f"arena.height_m={round(w / aspect, 3)}", "arena.scale_with_robots=false"]
    placement = None
    if cfg.placement != "scenario":
        placement = cfg.placement
        if placement == "both":
            placement = "grid" if streams.generator("datagen/placement", *key).random() < 0.5 else "random"
        out.append(f"robots.placement={{kind: {placement}}}")
    if cfg.noise_frac is not None:
        out.append(f"sensor.noise_frac={uniform('noise_frac', cfg.noise_frac, 5)}")
    return Condition(n, tuple(out), placement)


def variant(parent: ControllerParams, index: int, scale: float, seed: int) -> ControllerParams:
    """Variant ``index`` (1-based) of ``parent``: each parameter scaled by ``1 + scale * N(0, 1)``, signs kept."""
    key = list(KNOWN_CONTROLLERS).index(parent.name) if parent.name in KNOWN_CONTROLLERS else 0
    rng = np.random.default_rng([seed, key, index])
    p = np.array([parent.v_f_mps, parent.omega_f_radps, parent.v_t_mps, parent.omega_t_radps])
    q = p * np.clip(1.0 + scale * rng.standard_normal(4), 0.05, None)
    limits = np.array([MAX_SPEED_MPS, MAX_OMEGA_RADPS, MAX_SPEED_MPS, MAX_OMEGA_RADPS])
    q = np.clip(q, -limits, limits)
    return ControllerParams(f"{parent.name}v{index}", *(float(v) for v in q), parent.behavior)


def _spec(c: ControllerParams) -> str:
    return json.dumps({"v_f_mps": c.v_f_mps, "omega_f_radps": c.omega_f_radps, "v_t_mps": c.v_t_mps,
                       "omega_t_radps": c.omega_t_radps, "behavior": c.behavior, "name": c.name})


def episode_scenario(cfg: DatagenConfig, controller: ControllerParams, n_robots: int, seed: int,
                     condition: tuple[str, ...] = ()):
    """The validated scenario of one episode: physics only, one controller, the episode's size and seed,
    then the drawn ``condition``'s overrides."""
    from ..scenario import load_scenario

    ref = controller.name if controller.name in KNOWN_CONTROLLERS else _spec(controller)
    # Physics only: rollouts need no classifier, protocol or radio (and must not depend on a classifier).
    overrides = [PHYSICS_ONLY, *cfg.overrides, f"robots.count={n_robots}", f"duration_s={cfg.duration_s}",
                 f"behavior.schedule=[{{controller: {ref}}}]", *condition]
    return load_scenario(cfg.scenario, overrides=overrides, seed=seed)


def _condition_scenario(cfg: DatagenConfig, ctrl: ControllerParams, cond: Condition, seed: int):
    """The episode's scenario and its placement note; a drawn grid that does not fit becomes random."""
    try:
        return episode_scenario(cfg, ctrl, cond.n_robots, seed, cond.overrides), None
    except UserError:
        if cond.placement != "grid":
            raise
    ovr = tuple(o for o in cond.overrides if not o.startswith("robots.placement="))
    ovr += ("robots.placement={kind: random}",)
    return episode_scenario(cfg, ctrl, cond.n_robots, seed, ovr), "grid does not fit the arena: random"


def _segment_field(seg: Any, name: str) -> Any:
    return seg[name] if isinstance(seg, dict) else getattr(seg, name)


def generate(cfg: DatagenConfig, on_episode: Callable[[int, str], None] | None = None) -> Dataset:
    """Simulate every episode of ``cfg`` and return the split dataset (not yet written)."""
    from .simulation import simulate

    streams, labels, records, episodes = [], [], [], []
    rate_hz = None
    first_scenario = None
    done = 0
    for name in cfg.controllers:
        parent = KNOWN_CONTROLLERS[name]
        for v in range(cfg.variants + 1):
            ctrl = parent if v == 0 else variant(parent, v, cfg.variant_scale, cfg.variant_seed)
            for slot, size in enumerate(cfg.size_slots()):
                for seed in cfg.seeds:
                    note = None
                    if cfg.draws():
                        cond = draw_condition(cfg, slot, size, seed, name, v)
                        sc, note = _condition_scenario(cfg, ctrl, cond, seed)
                    else:
                        sc = episode_scenario(cfg, ctrl, size, seed)
                    n = sc.robots.count
                    arena_w, arena_h = sc.arena.size_for(n)
                    if first_scenario is None:
                        first_scenario = sc.model_dump(mode="json")
                    rate_hz = rate_hz or sc.sensor.rate_hz
                    if abs(sc.sensor.rate_hz - rate_hz) > 1e-9:
                        raise UserError("all episodes must share one sensor rate", source="sensor.rate_hz")
                    result = simulate(sc)
                    seg = result.segments[0]
                    t_gt = _segment_field(seg, "t_gt_s")
                    ep = {"episode": len(episodes), "controller": ctrl.name, "base_controller": name, "variant": v,
                          "params": [ctrl.v_f_mps, ctrl.omega_f_radps, ctrl.v_t_mps, ctrl.omega_t_radps],
                          "behavior": parent.behavior, "seed": seed, "n_robots": n, "t_gt_s": t_gt,
                          "arena_w_m": arena_w, "arena_h_m": arena_h, "placement": sc.robots.placement.kind,
                          "noise_frac": sc.sensor.noise_frac}
                    if note:
                        ep["placement_note"] = note
                    if t_gt is None and (v > 0 or cfg.unconverged == "skip"):
                        ep.update(kept=False, reason="never reached t_GT of its behavior")
                    else:
                        start = cfg.min_start_s if t_gt is None else max(t_gt + cfg.settle_s, cfg.min_start_s)
                        ep.update(kept=True, start_s=start, reason="converged" if t_gt is not None else "kept unconverged")
                        for robot, (t, d) in enumerate(result.tof):
                            keep = np.asarray(t) >= start
                            streams.append(np.asarray(d)[keep])
                            labels.append(parent.behavior)
                            records.append({k: ep[k] for k in ("episode", "controller", "base_controller", "variant",
                                                                "seed", "n_robots", "t_gt_s", "start_s",
                                                                *CONDITION_KEYS)}
                                           | {"robot": robot, "end_s": cfg.duration_s})
                    episodes.append(ep)
                    done += 1
                    if on_episode:
                        on_episode(done, f"{ctrl.name} n={n} seed={seed}: {ep['reason']}")
    if not streams:
        raise UserError("no episode reached ground-truth convergence; nothing to write (try --unconverged keep "
                        "or a longer --duration)", source="datagen")
    info = {
        "name": "datagen",
        "datagen": asdict(cfg),
        "controllers": cfg.controllers,
        "seeds": cfg.seeds,
        "robots": sorted({e["n_robots"] for e in episodes if e["kept"]}) if cfg.robot_range else cfg.robots,
        "conditions": conditions_of([e for e in episodes if e["kept"]]),
        "episodes": episodes,
        "scenario": first_scenario,
        "code_version": code_version(),
        "window": cfg.window,
        "stride": cfg.stride,
    }
    return from_streams(streams, labels, sample_rate_hz=rate_hz, records=records, info=info)
