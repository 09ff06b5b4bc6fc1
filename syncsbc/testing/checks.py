"""The checks ``syncsbc check`` runs on a protocol class, as a library call.

Generic checks, searched with hypothesis over random schedules (``driver``) and shrunk to a minimal
counterexample when one fails: deterministic given its inputs, isolated (no state shared between
robots), actions and views well formed, message kinds and sizes declared, and the class's own
INVARIANTS. Then agreement: on random connected static graphs without loss, every robot fed noisy
predictions of one true class ends with that class as its synchronized belief (its internal belief,
for a protocol with ``SYNCHRONIZES = False``).
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable

from hypothesis import HealthCheck, Phase, Verbosity, find, settings
from hypothesis import strategies as st
from hypothesis.errors import NoSuchExample

from syncsbc.protocols.base import Protocol
from syncsbc.protocols.onehot import one_hot

from .driver import GENERIC_CHECKS, Failure, run_schedule
from .graphs import StaticGraph
from .harness import Harness, noisy_predictions
from .replay import counterexample, qualname, to_jsonable
from .strategies import connected_graphs, schedules

CHECK_TITLES = {
    "deterministic": "deterministic given its inputs",
    "isolated": "no shared state between robots",
    "well-formed": "actions and views well formed",
    "sizes": "message kinds and sizes declared",
    "invariants": "the protocol's own invariants",
    "agreement": "agreement on a connected static graph without loss",
}


@dataclass
class CheckResult:
    name: str
    ok: bool
    detail: str = ""
    counterexample: dict[str, Any] | None = None

    @property
    def title(self) -> str:
        return CHECK_TITLES.get(self.name, self.name)


@dataclass
class CheckReport:
    protocol: str
    results: list[CheckResult] = field(default_factory=list)

    @property
    def valid(self) -> bool:
        return all(r.ok for r in self.results)


def _settings(examples: int) -> settings:
    return settings(
        max_examples=max(1, int(examples)),
        database=None,
        deadline=None,
        derandomize=False,
        phases=[Phase.generate, Phase.shrink],
        suppress_health_check=list(HealthCheck),
        verbosity=Verbosity.quiet,
    )


def agreement_failure(
    factory: Callable[[int], Protocol],
    graph: StaticGraph,
    true_class: int,
    seed: int,
    n_classes: int,
    synchronizes: bool,
    horizon_s: float = 90.0,
) -> str | None:
    """Why robots on ``graph`` fed predictions of ``true_class`` do not all end believing it, or None."""
    try:
        robots = [factory(i) for i in range(graph.n)]
        trace = Harness(robots, graph, predictions=noisy_predictions(true_class, n_classes, margin=3.0, noise=0.3, seed=seed)).run(horizon_s)
    except Exception as exc:  # noqa: BLE001
        return f"running raised {exc!r}"
    which = "s" if synchronizes else "b"
    final = trace.final(which)
    want = one_hot(true_class, n_classes)
    if all(f == want for f in final):
        return None
    shown = ["-" if not any(f) else str(f.index(True)) for f in final]
    return f"after {horizon_s:g} s the robots' {which} name classes [{', '.join(shown)}], expected all {true_class}"


def check_protocol(
    cls: type[Protocol],
    *,
    n_classes: int = 3,
    params: dict[str, Any] | None = None,
    examples: int = 40,
    seed: int = 0,
    n_robots: int = 3,
    agreement_examples: int | None = None,
    horizon_s: float = 90.0,
    progress: Callable[[str], None] | None = None,
    only: Iterable[str] | None = None,
) -> CheckReport:
    """Run the checks (all, or those named in ``only``) on ``cls``, constructed as
    ``cls(robot_id, n_classes, **params)``. Each schedule search tries ``examples`` schedules."""
    params = dict(params or {})
    wanted = set(CHECK_TITLES) if only is None else set(only)
    unknown = wanted - set(CHECK_TITLES)
    if unknown:
        raise ValueError(f"unknown check(s) {sorted(unknown)}; known: {', '.join(CHECK_TITLES)}")
    generic = [name for name in GENERIC_CHECKS if name in wanted]

    def factory(i: int) -> Protocol:
        return cls(i, n_classes, **params)

    report = CheckReport(qualname(cls))
    rng = random.Random(seed)
    strategy = schedules(n_robots, n_classes)
    failures: dict[str, Failure] = {}

    replay = bool({"deterministic", "isolated"} & set(generic))

    def search(condition: Callable[[Failure], bool]) -> Failure | None:
        def fails(ops) -> bool:
            f = run_schedule(factory, n_robots, n_classes, ops, replay)
            return f is not None and condition(f)

        try:
            ops = find(strategy, fails, settings=_settings(examples), random=random.Random(rng.random()))
        except NoSuchExample:
            return None
        return run_schedule(factory, n_robots, n_classes, ops, replay)

    if generic:
        if progress:
            progress("schedules")
        first = search(lambda f: f.check in generic)
        if first is not None:
            failures[first.check] = first
            for name in generic:
                if name not in failures:
                    if progress:
                        progress(name)
                    found = search(lambda f, name=name: f.check == name)
                    if found is not None:
                        failures[name] = found
    for name in generic:
        f = failures.get(name)
        if f is None:
            report.results.append(CheckResult(name, True))
        else:
            doc = counterexample(cls, f.robot, n_classes, params, f.events, check=name, message=f.message)
            report.results.append(CheckResult(name, False, f"robot {f.robot}: {f.message}", doc))

    if "agreement" not in wanted:
        return report
    if progress:
        progress("agreement")
    n_agree = agreement_examples if agreement_examples is not None else max(1, examples // 8)
    sync = bool(getattr(cls, "SYNCHRONIZES", True))
    cases = st.tuples(connected_graphs(2, 6), st.integers(0, n_classes - 1), st.integers(0, 2**16))
    try:
        graph, true_class, case_seed = find(
            cases,
            lambda c: agreement_failure(factory, c[0], c[1], c[2], n_classes, sync, horizon_s) is not None,
            settings=_settings(n_agree),
            random=random.Random(rng.random()),
        )
    except NoSuchExample:
        report.results.append(CheckResult("agreement", True, f"{n_agree} graph(s), {'s' if sync else 'b'}"))
    else:
        why = agreement_failure(factory, graph, true_class, case_seed, n_classes, sync, horizon_s)
        doc = {
            "protocol": qualname(cls),
            "n_classes": n_classes,
            "params": to_jsonable(params),
            "check": "agreement",
            "message": why,
            "graph": {"n": graph.n, "edges": [list(e) for e in graph.edges]},
            "true_class": true_class,
            "seed": case_seed,
            "horizon_s": horizon_s,
            "predictions": "syncsbc.testing.noisy_predictions(true_class, n_classes, margin=3.0, noise=0.3, seed=seed)",
        }
        report.results.append(CheckResult("agreement", False, why or "", doc))
    return report
