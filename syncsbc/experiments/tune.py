"""Tuning Stage-1 belief rules with Optuna: per strategy, make internal beliefs form at t_GT, not before.

A tune file is a sweep's run set (scenario, set, grid, zip, seeds: the conditions every trial is scored
on) plus ``strategies``, ``trials``, the objective's weights and optionally a search ``space``
(docs/sweeps.md). Each trial picks parameters, runs every spec with them (through the same executors
as a sweep) and scores the runs. For each segment with a ground-truth time t_GT and each robot i, with
d_i = t_i^b - t_GT the delay of its first correct internal belief (seconds):

    cost_i = d_i                               if d_i >= 0   (late)
    cost_i = early_weight * (-d_i)             if d_i < 0    (before the swarm converged: penalised)
    cost_i = (t_end - t_GT) + miss_penalty_s   if it never formed that belief in the run

The trial's value, minimised, is the mean of cost_i over every robot of every segment of every run
(seconds). Segments without t_GT carry no timing and are skipped; a trial where no run reaches t_GT
is a UserError. Each strategy has its own study ``NAME-STRATEGY`` in one storage: by default Optuna's
journal file ``study.journal`` in the tune directory, or an RDB URL (``--storage``, shared by hosts).
The best parameters of each study are written as ``best-STRATEGY.yaml``, a file a scenario can
``include:``.
"""

from __future__ import annotations

import dataclasses
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import yaml
from pydantic import Field, field_validator

from ..errors import UserError
from ..measure.summary import Summary
from .store import lock_directory, write_atomic
from .sweep import RunSet, RunSpec, code_version, expand, format_override, read_run_set, run_spec, spec_id

STAGE1 = ("sample_hold", "averaging", "entropy", "variance")

#: Default search spaces: component.parameter (as under ``protocol:``) -> (low, high). Off-thresholds stay at
#: their defaults, which lie below every on-threshold here, so a sampled rule always counts up above where it
#: counts down.
_SAMPLE_HOLD = {"belief.tau": (0.34, 0.95), "belief.rho": (0.0, 10.0), "belief.hyst": (1, 10), "trigger.sigma": (0.0, 0.1)}
DEFAULT_SPACES: dict[str, dict[str, tuple[float, float]]] = {
    "sample_hold": _SAMPLE_HOLD,
    "averaging": {"belief.on": (0.41, 0.95), "belief.hyst": (1, 10)},
    "entropy": {"belief.on": (0.31, 0.95), "belief.hyst": (1, 10)},
    "variance": {"belief.on": (0.31, 0.95), "belief.max_d": (0.01, 0.5), "belief.hyst": (1, 10)},
    # Stage 1 of these stacks is Sample-and-Hold
    "pure_sh": _SAMPLE_HOLD, "esb": _SAMPLE_HOLD, "esi": _SAMPLE_HOLD,
}

JOURNAL = "study.journal"


class TuneFile(RunSet):
    """A tune file: the run set each trial is scored on, and what to tune."""

    strategies: list[str] = Field(default_factory=lambda: list(STAGE1), description="Built-in stacks, one study each.")
    trials: int = Field(30, ge=1, description="Finished trials per strategy (a rerun continues up to this).")
    early_weight: float = Field(2.0, ge=0, description="Cost per second a belief forms before t_GT (late costs 1 per second).")
    miss_penalty_s: float = Field(10.0, ge=0, description="Cost on top of (t_end - t_GT) for a robot that never forms the belief, s.")
    space: dict[str, dict[str, Any]] = Field(
        default_factory=dict,
        description="Per strategy, component.parameter (belief.tau) -> [low, high] or {low, high, log}; replaces that strategy's default space.",
    )
    sampler_seed: int = Field(0, ge=0, description="Seed of the TPE sampler.")

    @field_validator("strategies")
    @classmethod
    def _known(cls, names: list[str]) -> list[str]:
        return canonical_strategies(names)

    @field_validator("space")
    @classmethod
    def _space_names(cls, space: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
        from syncsbc.protocols.registry import canonical_name

        return {canonical_name(name): entries for name, entries in space.items()}


def canonical_strategies(names: list[str]) -> list[str]:
    """Built-in stack names, canonical; ValueError for an unknown or repeated one."""
    from syncsbc.protocols.registry import STACKS, canonical_name

    out = [canonical_name(n) for n in names]
    for name in out:
        if name not in STACKS:
            raise ValueError(f"unknown strategy {name!r}; built-in: {', '.join(STACKS)}")
    if not out or len(set(out)) != len(out):
        raise ValueError("give one or more distinct strategies")
    return out


@dataclass(frozen=True)
class Param:
    """One tuned protocol parameter: a float or int range, optionally log-scaled."""

    name: str
    low: float
    high: float
    integer: bool
    log: bool = False

    def suggest(self, trial) -> float | int:
        if self.integer:
            return trial.suggest_int(self.name, int(self.low), int(self.high), log=self.log)
        return trial.suggest_float(self.name, float(self.low), float(self.high), log=self.log)


def tunable(strategy: str, rules: str = "ours") -> dict[str, type]:
    """``component.parameter`` -> its type (int, float, str), for every parameter stack ``strategy`` reads
    under rule set ``rules`` (``protocol.rules``)."""
    import dataclasses
    import typing

    from syncsbc.protocols.registry import stacks_for

    out = {}
    for component, kind in stacks_for(rules)[strategy].COMPONENTS.items():
        hints = typing.get_type_hints(kind)
        out.update({f"{component}.{f.name}": hints[f.name] for f in dataclasses.fields(kind)})
    return out


def parse_space(strategy: str, entries: dict[str, Any], source: str, rules: str = "ours") -> list[Param]:
    """Params from ``{component.parameter: [low, high] | {low, high, log}}``; int or float as the parameter is
    (of the stack's ``rules`` variant)."""
    known = tunable(strategy, rules)
    params = []
    for name, spec in entries.items():
        where = f"space.{strategy}.{name}"
        if name not in known:
            raise UserError(f"not a parameter of stack {strategy}; valid: {', '.join(known)}", source=source, field=where)
        annotation = known[name]
        if annotation not in (int, float):
            raise UserError("not a numeric parameter", source=source, field=where)
        log = False
        if isinstance(spec, dict):
            unknown = set(spec) - {"low", "high", "log"}
            if unknown or not {"low", "high"} <= set(spec):
                raise UserError("expected {low, high} and optionally log", source=source, field=where)
            low, high, log = spec["low"], spec["high"], bool(spec.get("log", False))
        elif isinstance(spec, (list, tuple)) and len(spec) == 2:
            low, high = spec
        else:
            raise UserError("expected [low, high] or {low, high, log}", source=source, field=where)
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (low, high)) or not low <= high:
            raise UserError(f"need numbers low <= high, got {low!r}, {high!r}", source=source, field=where)
        if log and low <= 0:
            raise UserError("a log range needs low > 0", source=source, field=where)
        params.append(Param(name, low, high, annotation is int, log))
    if not params:
        raise UserError("empty search space", source=source, field=f"space.{strategy}")
    return params


@dataclass
class Tune:
    """A validated tune file: per strategy its run specs (``protocol.stack`` set) and search space."""

    name: str
    source: str
    file: TuneFile
    specs: dict[str, list[RunSpec]]
    spaces: dict[str, list[Param]]


def nested(values: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """``{"belief.tau": 0.5}`` -> ``{"belief": {"tau": 0.5}}`` (the shape of the ``protocol`` section)."""
    out: dict[str, dict[str, Any]] = {}
    for key, value in values.items():
        component, _, name = key.partition(".")
        out.setdefault(component, {})[name] = value
    return out


def with_params(spec: RunSpec, values: dict[str, Any]) -> RunSpec:
    """``spec`` with protocol parameters (``component.parameter`` -> value) set; overrides, scenario and id follow."""
    protocol = dict(spec.scenario["protocol"])
    for component, given in nested(values).items():
        protocol[component] = {**(protocol.get(component) or {}), **given}
    scenario = dict(spec.scenario, protocol=protocol)
    overrides = spec.overrides + tuple(format_override(f"protocol.{k}", v) for k, v in values.items())
    return dataclasses.replace(spec, id=spec_id(scenario, overrides), overrides=overrides, scenario=scenario)


def _rules(tf: "TuneFile", extra_overrides: list[str]) -> str:
    """The rule set the tune's runs use: ``protocol.rules`` of ``set`` or an extra override, else ours."""
    rules = str(tf.set.get("protocol.rules", "ours"))
    for o in extra_overrides:
        key, _, value = o.partition("=")
        if key.strip() == "protocol.rules":
            rules = value.strip()
    return rules


def load_tune(path: str | Path, extra_overrides: list[str] = (), strategies: list[str] | None = None) -> Tune:
    """Read and validate a tune file: every run's scenario loads, and each space's bounds validate."""
    from ..scenario import scenario_from_dict

    path = Path(path)
    source = str(path)
    tf = read_run_set(path, TuneFile)
    if strategies:
        try:
            tf = tf.model_copy(update={"strategies": canonical_strategies(list(strategies))})
        except ValueError as exc:
            raise UserError(str(exc), source="--strategy") from None
    keys = list(tf.set) + tf.varied_keys() + [o.split("=", 1)[0].strip() for o in extra_overrides]
    if any(k == "protocol.stack" or k == "protocol" for k in keys):
        raise UserError("chosen by 'strategies' in a tune file; do not set it", source=source, field="protocol.stack")
    taken = {k.split(".", 1)[1] for k in keys if k.startswith("protocol.")}
    specs, spaces = {}, {}
    for strategy in tf.strategies:
        if strategy not in tf.space and strategy not in DEFAULT_SPACES:
            raise UserError(f"no default search space for {strategy!r}; give space.{strategy}", source=source)
        entries = tf.space.get(strategy, DEFAULT_SPACES.get(strategy))
        spaces[strategy] = parse_space(strategy, dict(entries), source, _rules(tf, extra_overrides))
        specs[strategy] = expand(tf, path.parent, [*extra_overrides, f"protocol.stack={strategy}"], source=source)
        for p in spaces[strategy]:
            if any(p.name == k or p.name.startswith(k + ".") for k in taken):
                raise UserError("tuned, so it cannot also be set", source=source, field=f"protocol.{p.name}")
            for bound in (p.low, p.high):
                probe = with_params(specs[strategy][0], {p.name: int(bound) if p.integer else float(bound)})
                try:
                    scenario_from_dict(probe.scenario, source=source)
                except UserError as exc:
                    raise UserError(f"space.{strategy}.{p.name} = {bound}: {exc}") from None
    unused = set(tf.space) - set(tf.strategies)
    if unused:
        raise UserError(f"space for {', '.join(sorted(unused))}, which is not among the strategies", source=source)
    return Tune(tf.name or path.stem, source, tf, specs, spaces)


@dataclass
class Cost:
    """Sums of the objective over robots: ``total`` seconds over ``robots``; ``late_s`` sums d_i >= 0."""

    total: float = 0.0
    robots: int = 0
    late_s: float = 0.0
    late: int = 0
    early: int = 0
    missed: int = 0
    segments: int = 0

    def add(self, other: "Cost") -> "Cost":
        return Cost(*(getattr(self, f.name) + getattr(other, f.name) for f in dataclasses.fields(self)))

    def attrs(self) -> dict[str, float]:
        """Per-trial statistics kept with the trial: mean late delay (s), fractions early and missed."""
        n = max(self.robots, 1)
        return {"late_mean_s": self.late_s / self.late if self.late else None, "early_fraction": self.early / n,
                "missed_fraction": self.missed / n, "segments": self.segments, "robots": self.robots}


def belief_cost(summary: Summary, early_weight: float, miss_penalty_s: float) -> Cost:
    """The objective's sums for one run's summary (see the module docstring)."""
    cost = Cost()
    for seg in summary.sync_segments():
        t_gt = seg.t_gt_s
        delays = seg.formation_delay_s
        if t_gt is None or delays is None:
            continue
        cost.segments += 1
        for d in delays:
            cost.robots += 1
            if d is None:
                cost.missed += 1
                cost.total += (seg.t_end - t_gt) + miss_penalty_s
            elif d < 0:
                cost.early += 1
                cost.total += early_weight * -d
            else:
                cost.late += 1
                cost.late_s += d
                cost.total += d
    return cost


def open_storage(url: str | None, directory: Path):
    """Optuna storage: the journal file in ``directory`` by default, else the RDB at ``url``.

    A URL that cannot be opened is a UserError (nothing is created)."""
    import optuna

    if url is None:
        from optuna.storages.journal import JournalFileBackend

        return optuna.storages.JournalStorage(JournalFileBackend(str(directory / JOURNAL)))
    if "://" not in url:
        raise UserError(f"{url!r} is not a database URL like postgresql://USER@HOST/DB or sqlite:///FILE", source="--storage")
    try:
        return optuna.storages.RDBStorage(url, engine_kwargs={"pool_pre_ping": True})
    except Exception as exc:  # any driver or connection error: the URL cannot be used
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise UserError(f"cannot open {url}: {first}", source="--storage") from None


def _run_tagged(item: tuple[int, RunSpec]) -> dict[str, Any]:
    return run_spec(item[1])


@dataclass
class StrategyResult:
    """The best of one study, and where its override file went."""

    strategy: str
    study: str
    finished: int
    best_value: float | None = None
    best_params: dict[str, Any] = field(default_factory=dict)
    best_trial: int | None = None
    attrs: dict[str, Any] = field(default_factory=dict)
    override_file: str | None = None


def tune_strategy(tune: Tune, strategy: str, storage, executor, out: Path, *,
                  trials: int | None = None, progress: Callable[[int, int, float | None], None] | None = None,
                  fail_stale: bool = False) -> StrategyResult:
    """Run one study until it has ``trials`` finished trials (default: the file's); write its best override file.

    A trial whose runs raised counts as finished (failed); ``progress(finished, trials, best)`` is called
    after each trial. ``fail_stale`` marks trials left RUNNING by a killed tune as failed, uncounted (only
    safe when nobody else uses the storage).
    """
    import optuna
    from optuna.trial import TrialState

    from .executors import completed

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    tf, budget = tune.file, trials or tune.file.trials
    study_name = f"{tune.name}-{strategy}"
    study = optuna.create_study(storage=storage, study_name=study_name, direction="minimize", load_if_exists=True,
                                sampler=optuna.samplers.TPESampler(seed=tf.sampler_seed))
    if fail_stale:
        for stale in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
            study.tell(stale.number, state=TrialState.FAIL)
    specs, space = tune.specs[strategy], tune.spaces[strategy]
    open_trials: dict[int, dict[str, Any]] = {}

    def finished() -> int:
        """Trials that count: scored ones, and failed ones whose runs raised (not those a kill left behind)."""
        return sum(1 for t in study.get_trials(deepcopy=False) if t.state in (TrialState.COMPLETE, TrialState.PRUNED)
                   or (t.state == TrialState.FAIL and "error" in t.user_attrs))

    def items():
        while finished() + len(open_trials) < budget:
            trial = study.ask()
            values = {p.name: p.suggest(trial) for p in space}
            open_trials[trial.number] = {"trial": trial, "left": len(specs), "cost": Cost(), "error": None}
            for spec in specs:
                yield trial.number, with_params(spec, values)

    def best() -> float | None:
        done = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
        return min(t.value for t in done) if done else None

    if progress:
        progress(finished(), budget, best())
    for (number, _spec), record in completed(executor, _run_tagged, items()):
        entry = open_trials[number]
        entry["left"] -= 1
        if "error" in record:
            entry["error"] = entry["error"] or record["error"]
        else:
            entry["cost"] = entry["cost"].add(belief_cost(Summary.from_json(record["summary"]), tf.early_weight, tf.miss_penalty_s))
        if entry["left"]:
            continue
        del open_trials[number]
        trial, cost = entry["trial"], entry["cost"]
        for key, value in cost.attrs().items():
            trial.set_user_attr(key, value)
        if entry["error"]:
            trial.set_user_attr("error", entry["error"])
            study.tell(trial, state=TrialState.FAIL)
        elif cost.robots == 0:
            study.tell(trial, state=TrialState.FAIL)
            raise UserError("no run reached ground-truth convergence (t_GT) within duration_s, so belief timing "
                            "cannot be scored; lengthen duration_s or pick other conditions", source=tune.source)
        else:
            study.tell(trial, cost.total / cost.robots)
        if progress:
            progress(finished(), budget, best())
    result = StrategyResult(strategy, study_name, finished())
    if best() is not None:
        top = study.best_trial
        result.best_value, result.best_params, result.best_trial = top.value, dict(top.params), top.number
        result.attrs = dict(top.user_attrs)
        result.override_file = str(write_override(out / f"best-{strategy}.yaml", tune, result))
    return result


def write_override(path: Path, tune: Tune, result: StrategyResult) -> Path:
    """The best parameters as a scenario fragment (``protocol:`` section) with a comment saying where they came from."""
    header = (
        f"# syncsbc tune: best {result.strategy} parameters of study {result.study}\n"
        f"# objective {result.best_value:.4f} s (trial {result.best_trial} of {result.finished} finished), "
        f"early_weight {tune.file.early_weight}, miss_penalty_s {tune.file.miss_penalty_s}\n"
        f"# tune file {tune.source}; code {code_version()}\n"
        f"# Use it from a scenario:  include: [{path.name}]   (the including file wins on conflicts)\n"
    )
    body = yaml.safe_dump({"protocol": {"stack": result.strategy, **nested(result.best_params)}}, sort_keys=False)
    write_atomic(path, header + body)
    return path


def storage_label(storage, directory: Path) -> str:
    """Where a study lives, for tune.json: the journal path, or the RDB URL without its password."""
    url = getattr(storage, "url", None)
    if url is None:
        return str(directory / JOURNAL)
    from sqlalchemy.engine import make_url

    return make_url(url).render_as_string(hide_password=True)


def run_tune(tune: Tune, out_dir: str | Path, executor, *, storage=None, trials: int | None = None,
             progress: Callable[[str], Callable[[int, int, float | None], None]] | None = None) -> list[StrategyResult]:
    """Tune every strategy of ``tune`` in turn; write ``best-STRATEGY.yaml`` files and ``tune.json`` in ``out_dir``.

    ``storage`` is an opened Optuna storage (``open_storage(url, ...)``) or None for the journal file in
    ``out_dir``; ``progress(strategy)`` returns that strategy's ``progress(finished, trials, best)``.
    """
    out = Path(out_dir).resolve()
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"cannot create the tune directory: {exc.strerror}", source=str(out_dir)) from None
    lock_fd = lock_directory(out)
    try:
        used = storage if storage is not None else open_storage(None, out)
        results = [
            tune_strategy(tune, name, used, executor, out, trials=trials, progress=progress(name) if progress else None,
                          fail_stale=storage is None)
            for name in tune.specs
        ]
        path = out / "tune.json"
        earlier = json.loads(path.read_text(encoding="utf-8")).get("strategies", {}) if path.is_file() else {}
        summary = {
            "name": tune.name, "source": tune.source, "code_version": code_version(),
            "storage": storage_label(storage, out),
            "objective": {"early_weight": tune.file.early_weight, "miss_penalty_s": tune.file.miss_penalty_s},
            "strategies": {**earlier, **{r.strategy: {k: v for k, v in vars(r).items() if k != "strategy"} for r in results}},
        }
        write_atomic(path, json.dumps(summary, indent=1) + "\n")
        return results
    finally:
        os.close(lock_fd)
