"""Episode generation (``syncsbc datagen``): controller rollouts turned into a labelled ToF dataset.

For each controller (a known one, or a seeded variant of it), swarm size and seed, one episode is
simulated. Its stabilized part starts at ``max(t_GT + settle_s, min_start_s)``, t_GT being the ground-truth
convergence time of the controller's behavior; each robot's ToF readings from then on form one stream,
labelled with the behavior, which :func:`~syncsbc.learn.dataset.from_streams` splits 70/15/15.

A variant multiplies each of the four parameters (V_f, a_f, V_t, a_t) by ``1 + variant_scale * N(0, 1)``
from a Generator seeded by (``variant_seed``, controller, variant number), keeping signs and the HeRo
limits. A variant is kept only if its episodes reach t_GT of the parent's behavior (checked per episode).
Episodes that never reach t_GT are skipped, or with ``unconverged="keep"`` used from ``min_start_s``.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from typing import Any, Callable, Literal

import numpy as np

from ..core.controllers import KNOWN_CONTROLLERS, ControllerParams, known_id
from ..errors import UserError
from ..learn.dataset import Dataset, from_streams
from ..learn.provenance import code_version
from ..scenario.classifier import DEFAULT_STRIDE, DEFAULT_WINDOW

#: HeRo firmware limits the variants are clipped to: linear m/s, angular rad/s.
MAX_SPEED_MPS = 0.20
MAX_OMEGA_RADPS = 8.0
#: Override applied first to every episode (``--set`` may change it).
PHYSICS_ONLY = "protocol.stack=none"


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

    def __post_init__(self) -> None:
        bad = [c for c in self.controllers if known_id(c) is None]
        if bad or not self.controllers:
            raise UserError(f"unknown controller(s) {bad}; known: {', '.join(KNOWN_CONTROLLERS)}", source="--controllers")
        self.controllers = [known_id(c) for c in self.controllers]
        if not self.seeds or not self.robots:
            raise UserError("give at least one seed and one swarm size", source="datagen")
        if self.unconverged not in ("skip", "keep"):
            raise UserError(f"unconverged must be 'skip' or 'keep', not {self.unconverged!r}", source="--unconverged")
        if self.duration_s <= self.min_start_s:
            raise UserError(f"duration {self.duration_s} s leaves nothing after --min-start {self.min_start_s} s",
                            source="--duration")

    def episode_count(self) -> int:
        return len(self.controllers) * (1 + self.variants) * len(self.seeds) * len(self.robots)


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


def episode_scenario(cfg: DatagenConfig, controller: ControllerParams, n_robots: int, seed: int):
    """The validated scenario of one episode: physics only, one controller, the episode's size and seed."""
    from ..scenario import load_scenario

    ref = controller.name if controller.name in KNOWN_CONTROLLERS else _spec(controller)
    # Physics only: rollouts need no classifier, protocol or radio (and must not depend on a classifier).
    overrides = [PHYSICS_ONLY, *cfg.overrides, f"robots.count={n_robots}", f"duration_s={cfg.duration_s}",
                 f"behavior.schedule=[{{controller: {ref}}}]"]
    return load_scenario(cfg.scenario, overrides=overrides, seed=seed)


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
            for n in cfg.robots:
                for seed in cfg.seeds:
                    sc = episode_scenario(cfg, ctrl, n, seed)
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
                          "behavior": parent.behavior, "seed": seed, "n_robots": n, "t_gt_s": t_gt}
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
                                                                "seed", "n_robots", "t_gt_s", "start_s")}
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
        "robots": cfg.robots,
        "episodes": episodes,
        "scenario": first_scenario,
        "code_version": code_version(),
        "window": cfg.window,
        "stride": cfg.stride,
    }
    return from_streams(streams, labels, sample_rate_hz=rate_hz, records=records, info=info)
