"""The checks ``syncsbc check`` runs on a protocol class, as a library call.

Schedule checks, searched with hypothesis over random schedules (``driver``, run to the end by
``collect`` so that every check is judged on its own) and shrunk to a minimal counterexample per
failing check: deterministic given its inputs, isolated (no state shared between robots), actions and
views well formed, message kinds and sizes declared, the class's own INVARIANTS, and the
specifications of the shipped components it is built on (``specs``). Then two harness checks on
random connected static graphs, robots fed noisy predictions of one true class and booting at drawn
offsets (out of phase within the simulator's boot jitter, or all at t = 0): *agreement* without
loss, and *liveness* under loss, duplication and jitter (every message kind gets repeated chances,
since every loss is an independent draw): every robot ends with that class as its synchronized
belief (its internal belief, for a protocol with ``SYNCHRONIZES = False``).

A search that hypothesis finds flaky (the same schedule passes once and fails once: the protocol's
behavior depends on something outside its inputs, kept across instances) is a failure of
``isolated`` when the class's attributes changed between the two runs and of ``deterministic``
otherwise, with the schedule shrunk by removing operations while two runs still differ.
"""

from __future__ import annotations

import copy
import random
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Sequence

from hypothesis import HealthCheck, Phase, Verbosity, find, settings
from hypothesis import strategies as st
from hypothesis.errors import Flaky, NoSuchExample

from syncsbc.protocols.base import Protocol
from syncsbc.protocols.onehot import one_hot

from .collect import CollectingDriver, first_step, run_all, shared_object
from .driver import Failure, canonical, class_state
from .graphs import StaticGraph
from .harness import Harness, noisy_predictions
from .replay import counterexample, qualname, to_jsonable
from .specs import observers_for
from .strategies import BOOT_JITTER_S, boot_offsets, connected_graphs, schedules

#: Every check, in the order ``syncsbc check`` reports them.
CHECK_TITLES = {
    "deterministic": "deterministic given its inputs",
    "isolated": "no shared state between robots",
    "well-formed": "actions and views well formed",
    "sizes": "message kinds and sizes declared",
    "invariants": "the protocol's own invariants",
    "specs": "the shipped components' specifications",
    "agreement": "agreement on a connected static graph without loss",
    "liveness": "every robot concludes under loss, duplicates and jitter",
}
SCHEDULE_CHECKS = ("deterministic", "isolated", "well-formed", "sizes", "invariants", "specs")
HARNESS_CHECKS = ("agreement", "liveness")

#: The network of the liveness check: per-delivery loss and duplication, delay + exponential jitter (s).
LIVENESS_NET = {"loss": 0.3, "duplicate": 0.05, "delay_s": 0.01, "jitter_s": 0.05}


@dataclass
class CheckResult:
    name: str
    ok: bool
    detail: str = ""
    counterexample: dict[str, Any] | None = None
    skipped: bool = False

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

    @property
    def failed(self) -> list[str]:
        return [r.name for r in self.results if not r.ok]


def _settings(examples: int, shrink: bool = True) -> settings:
    return settings(
        max_examples=max(1, int(examples)),
        database=None,
        deadline=None,
        derandomize=False,
        phases=[Phase.generate, Phase.shrink] if shrink else [Phase.generate],
        suppress_health_check=list(HealthCheck),
        verbosity=Verbosity.quiet,
    )


# --------------------------------------------------------------------------- harness checks


def conclusion_failure(
    factory: Callable[[int], Protocol],
    graph: StaticGraph,
    true_class: int,
    seed: int,
    n_classes: int,
    synchronizes: bool,
    horizon_s: float = 90.0,
    net: dict[str, float] | None = None,
    start_s: Sequence[float] | None = None,
) -> str | None:
    """Why robots on ``graph`` fed predictions of ``true_class`` (over ``net``: Harness loss,
    duplicate, delay_s, jitter_s; none by default), robot i booting at ``start_s[i]`` s (all at 0 by
    default), do not all end believing it, or None."""
    try:
        robots = [factory(i) for i in range(graph.n)]
        predictions = noisy_predictions(true_class, n_classes, margin=3.0, noise=0.3, seed=seed)
        trace = Harness(robots, graph, predictions=predictions, seed=seed, start_s=start_s,
                        **(net or {})).run(horizon_s)
    except Exception as exc:  # noqa: BLE001
        return f"running raised {exc!r}"
    which = "s" if synchronizes else "b"
    final = trace.final(which)
    want = one_hot(true_class, n_classes)
    if all(f == want for f in final):
        return None
    shown = ["-" if not any(f) else str(f.index(True)) for f in final]
    lossy = f" at {net['loss']:.0%} loss" if net and net.get("loss") else ""
    boots = f" (boots at [{', '.join(f'{t:g}' for t in start_s)}] s)" if start_s is not None and any(start_s) else ""
    return (f"after {horizon_s:g} s{lossy}{boots} the robots' {which} name classes [{', '.join(shown)}], "
            f"expected all {true_class}")


@st.composite
def _cases(draw, lo: int, n_classes: int, boot_jitter_s: float):
    """(graph, true class, prediction seed, boot offsets s) for a harness check."""
    graph = draw(connected_graphs(lo, 6))
    return graph, draw(st.integers(0, n_classes - 1)), draw(st.integers(0, 2**16)), draw(boot_offsets(graph.n, boot_jitter_s))


def _harness_check(name, cls, factory, params, n_classes, examples, rng, horizon_s, net, shrink=True,
                   boot_jitter_s: float = BOOT_JITTER_S) -> CheckResult:
    sync = bool(getattr(cls, "SYNCHRONIZES", True))
    lo = 3 if net else 2
    cases = _cases(lo, n_classes, boot_jitter_s)

    def fails(c) -> bool:
        return conclusion_failure(factory, c[0], c[1], c[2], n_classes, sync, horizon_s, net, c[3]) is not None

    # tried first, as the schedule checks' probes are: the simplest case (a star of lo robots, class 0,
    # seed 0) with every robot booting at t = 0, since the search's first case boots them out of phase
    probe = (StaticGraph(lo, tuple((0, i) for i in range(1, lo))), 0, 0, (0.0,) * lo)
    search_seed = rng.random()
    try:
        if boot_jitter_s > 0 and fails(probe):  # (at 0 jitter the search's first case is the probe)
            graph, true_class, case_seed, start_s = probe
        else:
            graph, true_class, case_seed, start_s = find(cases, fails, settings=_settings(examples, shrink),
                                                         random=random.Random(search_seed))
    except NoSuchExample:
        boots = f", boots within {boot_jitter_s:g} s" if boot_jitter_s > 0 else ", boots at 0"
        return CheckResult(name, True, f"{examples} graph(s), {'s' if sync else 'b'}{boots}")
    except Flaky:
        return CheckResult(name, False, "the same graph, classes, seed and boots concluded once and not once: the "
                           "protocol depends on something outside its inputs (run the deterministic check)")
    except Exception as exc:  # noqa: BLE001 - never crash the kit
        return CheckResult(name, False, f"the check itself could not run: {exc!r}")
    why = conclusion_failure(factory, graph, true_class, case_seed, n_classes, sync, horizon_s, net, start_s)
    if why and any(start_s) and conclusion_failure(factory, graph, true_class, case_seed, n_classes, sync,
                                                   horizon_s, net) is None:
        why += "; booting all at t = 0 the same robots do conclude: the protocol needs the robots to boot in phase"
    doc = {
        "protocol": qualname(cls),
        "n_classes": n_classes,
        "params": to_jsonable(params),
        "check": name,
        "message": why,
        "graph": {"n": graph.n, "edges": [list(e) for e in graph.edges]},
        "true_class": true_class,
        "seed": case_seed,
        "start_s": [float(t) for t in start_s],
        "horizon_s": horizon_s,
        "net": dict(net or {}),
        "predictions": "syncsbc.testing.noisy_predictions(true_class, n_classes, margin=3.0, noise=0.3, seed=seed)",
    }
    return CheckResult(name, False, why or "", doc)


# --------------------------------------------------------------------------- schedule checks


class _Search:
    """Hypothesis searches over schedules for one protocol class; remembers what each run found."""

    def __init__(self, cls, factory, n_robots, n_classes, examples, rng, shrink=True):
        self.cls, self.factory, self.shrink = cls, factory, shrink
        self.n, self.m = n_robots, n_classes
        self.examples, self.rng = examples, rng
        self.strategy = schedules(n_robots, n_classes)
        self.observers = observers_for(cls)
        self.seen: dict[str, list] = {}  #: check -> first schedule seen failing it
        self.flaky: list | None = None
        self.error: str | None = None

    def run(self, ops) -> dict[str, Failure]:
        return run_all(self.factory, self.n, self.m, ops, self.observers())

    def probes(self) -> list[list]:
        """Fixed schedules tried before the random search: calm spells on one class then another,
        bursts delivered again, a restart amid them, an echo, and a silence longer than a neighbour
        table's expiry -- deep states in few operations."""
        def peak(k: int) -> tuple[float, ...]:
            rest = 0.1 / (self.m - 1)
            return tuple(0.9 if i == k else rest for i in range(self.m))

        a, b = peak(0), peak(1 % self.m)
        return [
            [("run", a, 12.0), ("redeliver", 12), ("run", a, 4.0), ("restart", 0), ("redeliver", 12), ("tick", 0.6),
             ("run", b, 14.0), ("redeliver", 12), ("echo", 0), ("run", b, 4.0)],
            [("run", a, 8.0), ("restart", 1), ("deliver", 0, 1), ("deliver", 1, 1), ("tick", 0.5), ("tick", 0.5),
             ("run", a, 6.0), ("run", b, 12.0), ("redeliver", 6), ("tick", 4.0), ("run", b, 2.0)],
        ]

    def probe(self, wanted: set[str]) -> dict[str, tuple[list, Failure]]:
        """{check: (probe schedule, failure)} for the checks in ``wanted`` a probe fails."""
        hits: dict[str, tuple[list, Failure]] = {}
        for ops in self.probes():
            try:
                found = self.run(ops)
            except Exception:  # noqa: BLE001 - the random search reports what the kit cannot run
                continue
            for name, f in found.items():
                self.seen.setdefault(name, list(ops))
                if name in wanted:
                    hits.setdefault(name, (list(ops), f))
        return hits

    def search(self, wanted: set[str]) -> tuple[list | None, dict[str, Failure]]:
        """A shrunk schedule failing one of ``wanted`` and its failures, or (None, {})."""
        verdicts: dict[str, bool] = {}

        def fails(ops) -> bool:
            found = self.run(ops)
            for name in found:
                self.seen.setdefault(name, list(ops))
            verdict = bool(wanted & set(found))
            key = repr(ops)
            if verdicts.setdefault(key, verdict) != verdict and self.flaky is None:
                self.flaky = list(ops)
            return verdict

        try:
            ops = find(self.strategy, fails, settings=_settings(self.examples, self.shrink),
                       random=random.Random(self.rng.random()))
        except NoSuchExample:
            return None, {}
        except Flaky:
            if self.flaky is None:
                self.flaky = next(iter(self.seen.values()), None)
            return None, {}
        except Exception as exc:  # noqa: BLE001 - a failure of the kit itself: reported, never raised
            self.error = f"the check itself could not run: {exc!r}"
            return None, {}
        return ops, self.run(ops)

    # ---------------------------------------------------------------- flakiness

    def _outputs(self, ops) -> tuple[list, dict[str, Any]]:
        before = class_state(self.cls)
        driver = CollectingDriver(self.factory, self.n, self.m, self.observers())
        for op in ops:
            if driver.failure is not None:
                break
            driver.apply(op)
        return driver.outputs, before

    def differs(self, ops) -> str | None:
        """'isolated' or 'deterministic' when two runs of ``ops`` with fresh instances differ, else None."""
        try:
            first, state0 = self._outputs(ops)
            second, state1 = self._outputs(ops)
        except Exception:  # noqa: BLE001
            return None
        if canonical(first) == canonical(second):
            return None
        if state0 != state1 or class_state(self.cls) != state1:
            return "isolated"
        try:
            shared = shared_object(self.factory(0), self.factory(1)) if self.n > 1 else None
        except Exception:  # noqa: BLE001
            shared = None
        return "isolated" if shared else "deterministic"

    def shrink_flaky(self, ops) -> tuple[str, list] | None:
        """(check, a shorter schedule whose two runs still differ), or None when none differ."""
        check = self.differs(ops)
        if check is None:
            return None
        ops = list(ops)
        size = max(1, len(ops) // 2)
        while size >= 1:
            k = 0
            while k < len(ops):
                trial = ops[:k] + ops[k + size:]
                if trial and self.differs(trial) == check:
                    ops = trial
                else:
                    k += size
            size //= 2
        return check, ops


def _doc(cls, n_classes, params, n_robots, ops, f: Failure, check: str, step: int | None) -> dict[str, Any]:
    doc = counterexample(cls, f.robot, n_classes, params, f.events, check=check, message=f.message)
    doc["n_robots"] = int(n_robots)
    doc["schedule"] = to_jsonable(list(ops))
    doc["step"] = step
    return doc


def check_protocol(
    cls: type[Protocol],
    *,
    n_classes: int = 3,
    params: dict[str, Any] | None = None,
    examples: int = 40,
    seed: int = 0,
    n_robots: int = 3,
    agreement_examples: int | None = None,
    liveness_examples: int | None = None,
    horizon_s: float = 90.0,
    boot_jitter_s: float = BOOT_JITTER_S,
    progress: Callable[[str], None] | None = None,
    only: Iterable[str] | None = None,
    fail_fast: bool = False,
    shrink: bool = True,
) -> CheckReport:
    """Run the checks (all, or those named in ``only``) on ``cls``, constructed as
    ``cls(robot_id, n_classes, **params)``. Each schedule search tries ``examples`` schedules; the
    agreement and liveness checks try the simplest graph with every robot booting at t = 0, then
    ``examples // 8`` random graphs unless given, each robot booting at a drawn offset within
    ``boot_jitter_s`` s (out of phase, or all at 0; 0 boots all at 0). With ``fail_fast`` the
    checks stop at the first that fails (the rest are reported as not run); without ``shrink`` a
    counterexample is the first failing case found, not a minimal one (faster)."""
    params = dict(params or {})
    wanted = set(CHECK_TITLES) if only is None else set(only)
    unknown = wanted - set(CHECK_TITLES)
    if unknown:
        raise ValueError(f"unknown check(s) {sorted(unknown)}; known: {', '.join(CHECK_TITLES)}")
    generic = [name for name in SCHEDULE_CHECKS if name in wanted]

    def factory(i: int) -> Protocol:
        return cls(i, n_classes, **copy.deepcopy(params))  # each robot its own copy, as in a run

    report = CheckReport(qualname(cls))
    rng = random.Random(seed)
    results: dict[str, CheckResult] = {}
    stop = False

    if generic:
        if progress:
            progress("schedules")
        s = _Search(cls, factory, n_robots, n_classes, examples, rng, shrink)
        failures: dict[str, tuple[list, Failure]] = {}
        probed = s.probe(set(generic))
        if fail_fast and probed:
            failures.update(probed)
            ops = None
        else:
            ops, found = s.search(set(generic))
            for name, f in found.items():
                failures[name] = (ops, f)
        for name in generic:
            if name in failures or s.flaky is not None:
                continue
            if fail_fast and failures:
                break
            if ops is None and name not in s.seen:
                continue  # the joint search tried every example without a failure of any check
            if progress:
                progress(name)
            ops_n, found_n = s.search({name})
            if name in found_n:
                failures[name] = (ops_n, found_n[name])
            elif name in probed:
                failures[name] = probed[name]  # the search did not meet it again: the probe, unshrunk
        if s.flaky is not None:
            shrunk = s.shrink_flaky(s.flaky)
            check, flaky_ops = shrunk if shrunk else ("deterministic", s.flaky)
            why = ("the same schedule, run twice with fresh instances, gives different actions or views: "
                   + ("state kept in the class or module is shared by every instance" if check == "isolated"
                      else "the protocol reads something besides its inputs (wall clock, global RNG, ...)"))
            f = Failure(check, why, 0, [])
            doc = _doc(cls, n_classes, params, n_robots, flaky_ops, f, check, None)
            doc["flaky"] = True
            results[check] = CheckResult(check, False, f"{why} ({len(flaky_ops)} operation(s))", doc)
        for name in generic:
            if name in results:
                continue
            if name in failures:
                ops_n, f = failures[name]
                step = first_step(ops_n, factory, n_robots, n_classes, name, s.observers())
                doc = _doc(cls, n_classes, params, n_robots, ops_n, f, name, step)
                results[name] = CheckResult(name, False, f"robot {f.robot}: {f.message}", doc)
            elif s.error is not None:
                results[name] = CheckResult(name, False, s.error)
            elif fail_fast and (failures or s.flaky is not None):
                results[name] = CheckResult(name, True, "not run (--fail-fast)", skipped=True)
            else:
                results[name] = CheckResult(name, True)
        stop = fail_fast and not all(r.ok for r in results.values())

    n_agree = agreement_examples if agreement_examples is not None else max(1, examples // 8)
    n_live = liveness_examples if liveness_examples is not None else max(1, examples // 8)
    for name, n_cases, net in (("agreement", n_agree, None), ("liveness", n_live, LIVENESS_NET)):
        if name not in wanted:
            continue
        if stop:
            results[name] = CheckResult(name, True, "not run (--fail-fast)", skipped=True)
            continue
        if progress:
            progress(name)
        results[name] = _harness_check(name, cls, factory, params, n_classes, n_cases, rng, horizon_s, net, shrink,
                                       boot_jitter_s)
        stop = fail_fast and not results[name].ok
    report.results = [results[name] for name in CHECK_TITLES if name in results]
    return report


def schedule_failures(cls: type[Protocol], ops: Sequence[Sequence[Any]], *, n_classes: int = 3, n_robots: int = 3,
                      params: dict[str, Any] | None = None) -> dict[str, Failure]:
    """Every check's first failure on one schedule (what ``replay`` re-runs)."""
    params = dict(params or {})
    return run_all(lambda i: cls(i, n_classes, **params), n_robots, n_classes, ops, observers_for(cls)())
