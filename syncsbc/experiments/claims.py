"""The claims of REFERENCE.md "Paper results to reproduce", judged from the experiments' runs.

A judge computes numbers from the runs and picks a verdict; it returns a :class:`Finding`: the verdict
and, for the report's "ours" and "why" cells, the names of text pieces and the numbers they are filled
with. The words live in ``claims.md`` beside this module (one section per piece, ``{name}``
placeholders); :meth:`Finding.render` fills them into a :class:`Verdict`. The classifier claim reads
the bundled model card and the shipped architecture comparison (``data/architectures.json``).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace
from functools import lru_cache
from importlib import resources
from typing import Any, Callable

import numpy as np

from .measures import (CTRL, MEASURES, RULE_SETS, Run, anomalous_belief, anomaly_final, belief_spread_s, concluded_fraction,
                       delta_or_end_s, delta_s, first_prediction_s, formation_error_s, groups_mean,
                       messages_until_convergence, rules_of, stack_of)
from .runner import Result
from .stats import Stat, mean_se, pooled

REPRODUCED, PARTLY, NOT, NOT_RUN = "reproduced", "partly", "not reproduced", "not run"
BEHAVIORS = {"C1": "cyclic pursuit", "A1": "aggregation", "D1": "dispersal"}

Part = tuple[str, dict[str, Any]]  #: (text piece name in claims.md, its numbers)


class Num(float):
    """A number shown with 2 decimals by default, and as ``n/a`` when it is not finite."""

    def __format__(self, spec: str) -> str:
        return "n/a" if not math.isfinite(self) else float.__format__(self, spec or ".2f")


class Mean(Num):
    """A mean shown as :class:`Num` followed by its n: ``2.08 [n=9]``."""

    def __new__(cls, stat: Stat) -> "Mean":
        obj = super().__new__(cls, stat.mean)
        obj.n = stat.n
        return obj

    def __format__(self, spec: str) -> str:
        return f"{Num.__format__(self, spec)} [n={self.n}]"


@lru_cache(maxsize=1)
def texts() -> dict[str, str]:
    """The text pieces of claims.md: section name -> its lines joined by single spaces."""
    doc = resources.files("syncsbc.experiments").joinpath("claims.md").read_text(encoding="utf-8")
    out: dict[str, list[str]] = {}
    current = None
    for line in doc.splitlines():
        if line.startswith("## "):
            current = line[3:].strip()
            out[current] = []
        elif current is not None and line.strip():
            out[current].append(line.strip())
    return {k: " ".join(v) for k, v in out.items()}


def fill(parts: list[Part] | tuple[Part, ...]) -> str:
    """The text pieces ``parts`` with their numbers filled in, joined in order."""
    return "".join(texts()[name].format_map(numbers) for name, numbers in parts)


@dataclass(frozen=True)
class Verdict:
    """Our number for a claim, the verdict, and one line why (the report's cells)."""

    ours: str
    verdict: str
    why: str


@dataclass(frozen=True)
class Finding:
    """What a judge returns: the verdict, and the text pieces (with their numbers) of "ours" and "why"."""

    verdict: str
    ours: tuple[Part, ...]
    why: tuple[Part, ...] = ()
    ours_text: str = ""  #: a literal "ours" cell instead of pieces (only '-' for claims not scored)

    @property
    def numbers(self) -> dict[str, Any]:
        """Every number the finding's texts are filled with, by name."""
        out: dict[str, Any] = {}
        for _, numbers in self.ours + self.why:
            out.update(numbers)
        return out

    def render(self) -> Verdict:
        return Verdict(self.ours_text or fill(self.ours), self.verdict, fill(self.why))


def _finding(verdict: str, ours: list[Part], *why: Part) -> Finding:
    return Finding(verdict, tuple(ours), tuple(why))


@dataclass(frozen=True)
class Claim:
    """A claim of REFERENCE.md "Paper results to reproduce": the experiments it needs and its judge."""

    key: str
    text: str
    paper: str  #: the paper's number, as it states it
    needs: tuple[str, ...]
    judge: Callable[[dict[str, Result]], Finding]
    optional: tuple[str, ...] = ()  #: experiments the judge uses when they were run
    rules: tuple[str, ...] = RULE_SETS  #: the rule sets it is judged under, one row each (() : one row, rules -)


def _list(items, fmt: Callable[[Any], str], sep: str = ", ") -> str:
    return sep.join(fmt(x) for x in items)


# ---- the classifier ---------------------------------------------------------------------------------

def model_card() -> dict[str, Any]:
    """The bundled TCN's model card (syncsbc/learn/weights/tcn-default.json)."""
    return json.loads(resources.files("syncsbc.learn").joinpath("weights/tcn-default.json").read_text(encoding="utf-8"))


def architectures() -> dict[str, Any]:
    """The shipped six-architecture comparison (data/architectures.json; its table is in docs/classifier.md)."""
    return json.loads(resources.files("syncsbc.experiments").joinpath("data/architectures.json")
                      .read_text(encoding="utf-8"))


def architecture_ranking(comparison: dict[str, Any]) -> list[tuple[str, float]]:
    """(architecture, test accuracy) of a comparison's ``results``, best first; [] unless all six are there."""
    found = {name: float(r["accuracy"]) for name, r in (comparison.get("results") or {}).items()}
    if set(found) != {"tcn", "cnn", "gru", "lstm", "rnn", "transformer"}:
        return []
    return sorted(found.items(), key=lambda kv: -kv[1])


def _pm(comparison: dict[str, Any], arch: str) -> str:
    """``arch mean`` or, with a standard deviation over seeds, ``arch mean ± sd``."""
    r = comparison["results"][arch]
    sd = r.get("accuracy_sd")
    return f"{arch} {float(r['accuracy']):.3f}" + (f" ± {float(sd):.3f}" if sd else "")


def _apart(results: dict[str, Any], a: str, b: str) -> bool:
    """Whether the mean accuracies of architectures ``a`` and ``b`` differ by more than their standard
    deviations over training seeds together (error bars that do not overlap)."""
    bars = float(results[a].get("accuracy_sd") or 0.0) + float(results[b].get("accuracy_sd") or 0.0)
    return abs(float(results[a]["accuracy"]) - float(results[b]["accuracy"])) > bars


def judge_sbc(_results: dict[str, Result]) -> Finding:
    """Reproduced when the card's test accuracy is above 95% and the TCN's mean accuracy leads the comparison
    by more than the two leaders' standard deviations over training seeds together (their error bars do not
    overlap); partly when > 95% holds but the TCN leads within the error bars, trails the best within them
    (tied), or trails it beyond them."""
    acc = float(model_card()["test"]["accuracy"])
    comparison = architectures()
    ranking = architecture_ranking(comparison)
    held = PARTLY if acc > 0.95 else NOT
    if not ranking:
        return _finding(held, [("sbc.ours-card", {"accuracy": acc})], ("sbc.no-comparison", {}))
    best, best_acc = ranking[0]
    ours = [("sbc.ours", {"accuracy": acc, "best": best, "best_accuracy": best_acc})]
    res = comparison["results"]
    seeds = int(comparison.get("seeds_per_arch") or 1)
    if acc > 0.95 and best == "tcn":
        if seeds > 1 and _apart(res, "tcn", ranking[1][0]):
            return _finding(REPRODUCED, ours, ("sbc.reproduced", {}))
        return _finding(held, ours, ("sbc.within", {"top": _list(ranking[:2], lambda kv: _pm(comparison, kv[0])),
                                                    "seeds": seeds}))
    top = _list(ranking[:3], lambda kv: _pm(comparison, kv[0]))
    tcn_rank = [a for a, _ in ranking].index("tcn") + 1
    if seeds > 1 and not _apart(res, "tcn", best):
        return _finding(held, ours, ("sbc.tied", {"top": top, "tcn": _pm(comparison, "tcn"), "best": _pm(comparison, best),
                                                  "seeds": seeds}))
    return _finding(held, ours, ("sbc.close", {"top": top, "gap_points": 100 * (best_acc - ranking[2][1]),
                                               "streams": comparison.get("streams"), "seeds": seeds,
                                               "tcn": _pm(comparison, "tcn"), "tcn_rank": tcn_rank}))


# ---- Stage 1 ----------------------------------------------------------------------------------------

def stage1_ranking(runs: list[Run]) -> list[tuple[str, Stat]]:
    """Stage-1 strategies by pooled mean |t_b - t_GT| (behaviors and seeds pooled), lowest first."""
    stacks = list(dict.fromkeys(stack_of(r) for r in runs))
    ranked = [(st, mean_se(formation_error_s(r) for r in runs if stack_of(r) == st)) for st in stacks]
    return sorted(ranked, key=lambda kv: kv[1].mean if math.isfinite(kv[1].mean) else math.inf)


def late_fraction(runs: list[Run]) -> float:
    """Fraction of runs whose t_GT comes before the first classifier prediction."""
    with_gt = [r for r in runs if r.summary.t_gt_s is not None and math.isfinite(first_prediction_s(r.scenario))]
    if not with_gt:
        return float("nan")
    return sum(float(r.summary.t_gt_s) < first_prediction_s(r.scenario) for r in with_gt) / len(with_gt)


def _ranked(ranking: list[tuple[str, Stat]]) -> str:
    return _list(ranking, lambda kv: f"{kv[0]} {Mean(kv[1]):.1f}")


def judge_stage1(results: dict[str, Result]) -> Finding:
    runs = results["stage1"].runs
    ranking = stage1_ranking(runs)
    ours: list[Part] = [("stage1.ours", {"defaults": _ranked(ranking)})]
    tuned = results.get("stage1-tuned")
    if tuned is not None and tuned.runs:  # the paper tuned each strategy; judge the tuned ones when run
        ranking = stage1_ranking(tuned.runs)
        ours.append(("stage1.ours-tuned", {"tuned": _ranked(ranking)}))
    first = results.get("stage1-ewma-first")
    first_rank = stage1_ranking(first.runs) if first is not None and first.runs else []
    if first_rank:
        ours.append(("stage1.ours-first", {"first": _ranked(first_rank)}))
    which = "tuned" if tuned is not None and tuned.runs else "default"
    order = [s for s, _ in ranking]
    if order[:2] == ["sample_hold", "averaging"]:
        return _finding(REPRODUCED, ours, ("stage1.reproduced", {"which": which}))
    if order[0] == "sample_hold":
        return _finding(PARTLY, ours, ("stage1.sh-first", {"which": which, "second": order[1]}))
    why: list[Part] = [("stage1.not", {"best": order[0], "which": which})]
    first_s, late = first_prediction_s(runs[0].scenario), late_fraction(runs)
    if math.isfinite(first_s) and math.isfinite(late):
        window = "stage1.window-authors" if rules_of(runs[0]) == "authors" else "stage1.window"
        why.append((window, {"first_prediction_s": first_s, "late_percent": 100 * late}))
    if first_rank:
        why.append(("stage1.first-order", {"first": _ranked(first_rank)}))
        ties = []
        for ctrl, behavior in BEHAVIORS.items():
            means = [mean_se(formation_error_s(r) for r in first.runs
                             if stack_of(r) == st and r.params.get(CTRL) == ctrl).mean for st, _ in first_rank]
            if all(math.isfinite(m) for m in means) and max(means) - min(means) < 0.5:
                ties.append(f"{behavior} ({np.mean(means):.1f} s)")
        if ties:
            why.append(("stage1.ties", {"ties": " and ".join(ties)}))
    return _finding(NOT, ours, *why)


# ---- Stage 2 ----------------------------------------------------------------------------------------

def per_behavior(runs: list[Run], stack: str, fn=None, *, required: bool = False) -> dict[str, Stat]:
    """{controller: Stat of ``fn`` (default Delta)} of one stack's runs, per behavior that was run;
    ``required``: a behavior with no value for the stack is a ValueError (the claim cannot be scored)."""
    fn = fn or delta_or_end_s
    out = {c: pooled(runs, fn, protocol__stack=stack, behavior__schedule__0__controller=c)
           for c in BEHAVIORS if any(r.params.get(CTRL) == c for r in runs)}
    empty = [c for c, st in out.items() if st.n == 0]
    if required and empty:
        raise ValueError(f"no {stack} run of {', '.join(empty)} has a Delta")
    return out


def judge_stage2_bound(results: dict[str, Result]) -> Finding:
    runs = results["stage2"].runs
    parts, worst, means = [], 0.0, []
    for stack in ("esb", "esi"):
        stats = list(per_behavior(runs, stack, required=True).values())
        vals = [st.mean for st in stats]
        worst = max([worst] + vals)
        means.append(pooled(runs, delta_or_end_s, protocol__stack=stack))
        parts.append(f"{stack.upper()} (s) " + _list(stats, lambda st: f"{Mean(st)}", "/"))
    ours = [("stage2-bound.ours", {"per_stack": "; ".join(parts), "esb_mean": Mean(means[0]), "esi_mean": Mean(means[1]),
                                   "worst": worst})]
    means = [m.mean for m in means]
    if worst < 5 and max(means) < 1:
        return _finding(REPRODUCED, ours, ("stage2-bound.reproduced", {}))
    if worst < 5:
        return _finding(PARTLY, ours, ("stage2-bound.average", {}))
    return _finding(NOT if max(means) >= 5 else PARTLY, ours, ("stage2-bound.not", {}))


def judge_stage2_pure(results: dict[str, Result]) -> Finding:
    runs = results["stage2"].runs
    for stack in ("pure_sh", "esb", "esi"):
        per_behavior(runs, stack, required=True)
    pure = pooled(runs, delta_or_end_s, protocol__stack="pure_sh")
    other = max((pooled(runs, delta_or_end_s, protocol__stack=s) for s in ("esb", "esi")), key=lambda st: st.mean)
    others = other.mean
    ours = [("stage2-pure.ours", {"pure": Mean(pure), "others": Mean(other)})]
    if pure.mean > 10:
        return _finding(REPRODUCED, ours, ("stage2-pure.reproduced", {}))
    if pure.mean > 2 * others:
        pure_runs = [r for r in runs if stack_of(r) == "pure_sh"]
        spread = mean_se(belief_spread_s(r) for r in pure_runs)
        boot = float(pure_runs[0].scenario["control"]["boot_jitter_s"]) if pure_runs else float("nan")
        return _finding(PARTLY, ours, ("stage2-pure.partly", {"spread_s": spread.mean, "boot_jitter_s": boot}))
    return _finding(NOT, ours, ("stage2-pure.not", {}))


def judge_stage2_messages(results: dict[str, Result]) -> Finding:
    runs = results["stage2"].runs
    msg_stats = {s: pooled(runs, messages_until_convergence, protocol__stack=s) for s in ("pure_sh", "esb", "esi")}
    delta_stats = {s: pooled(runs, delta_or_end_s, protocol__stack=s) for s in ("esb", "esi")}
    for stack, st in {**msg_stats, **delta_stats}.items():
        if st.n == 0:
            raise ValueError(f"no {stack} run has a value")
    msgs = {s: st.mean for s, st in msg_stats.items()}
    delta = {s: st.mean for s, st in delta_stats.items()}
    ours = [("stage2-messages.ours", {**{f"msgs_{s}": Mean(v) for s, v in msg_stats.items()},
                                      **{f"delta_{s}": Mean(v) for s, v in delta_stats.items()}})]
    fewest = msgs["esi"] < min(msgs["esb"], msgs["pure_sh"])
    tightest = delta["esb"] < delta["esi"]
    if fewest and tightest:
        return _finding(REPRODUCED, ours, ("stage2-messages.reproduced", {}))
    if fewest or tightest:
        return _finding(PARTLY, ours, ("stage2-messages.fewest" if fewest else "stage2-messages.tightest", {}))
    return _finding(NOT, ours, ("stage2-messages.not", {}))


@dataclass(frozen=True)
class SplitEvidence:
    """ESI runs of the size-radius sweep that split into radio groups after t_GT, against those that did not."""

    split: Stat  #: Delta (s; never concluded: to the end) of the split runs
    whole: Stat  #: the same for runs in one group
    behaviors: tuple[str, ...]  #: the behaviors of the split runs
    groups: float  #: their mean group count

    @property
    def hurts(self) -> bool:
        """Splitting at least doubles ESI's Delta."""
        return self.split.n > 0 and self.whole.n > 0 and self.split.mean > 2 * self.whole.mean

    def part(self) -> Part:
        if not self.split.n:
            return ("stage2-split.no-split", {})
        return ("stage2-split.split", {"runs": self.split.n, "behaviors": ", ".join(self.behaviors),
                                       "groups": self.groups, "split": Mean(self.split),
                                       "whole": Mean(self.whole)})


def split_evidence(results: dict[str, Result]) -> SplitEvidence | None:
    """:class:`SplitEvidence` from the size-radius runs (None when that experiment was not run)."""
    sr = results.get("size-radius")
    if sr is None or not sr.runs:
        return None
    esi = [r for r in sr.runs if stack_of(r) == "esi" and math.isfinite(groups_mean(r))]
    split = [r for r in esi if groups_mean(r) > 1.05]
    whole = [r for r in esi if groups_mean(r) <= 1.05]
    return SplitEvidence(mean_se(delta_or_end_s(r) for r in split), mean_se(delta_or_end_s(r) for r in whole),
                         tuple(sorted({BEHAVIORS.get(r.params.get(CTRL), "?") for r in split})),
                         mean_se(groups_mean(r) for r in split).mean if split else float("nan"))


def judge_stage2_split(results: dict[str, Result]) -> Finding:
    runs = results["stage2"].runs
    per = per_behavior(runs, "esi", required=True)
    worst = max(per, key=lambda c: per[c].mean if math.isfinite(per[c].mean) else -1)
    groups = per_behavior(runs, "esi", groups_mean)
    ours: list[Part] = [("stage2-split.ours", {"per_behavior": _list(per.items(),
                                                                      lambda kv: f"{BEHAVIORS[kv[0]]} {Mean(kv[1])}")})]
    if any(st.n for st in groups.values()):
        ours.append(("stage2-split.ours-groups", {"groups": _list(groups.items(),
                                                                  lambda kv: f"{BEHAVIORS[kv[0]]} {Mean(kv[1])}")}))
    ev = split_evidence(results)
    evidence = [ev.part()] if ev is not None else []
    if per[worst].mean < 1:
        agg = groups.get("A1")
        whole = agg is not None and agg.n and agg.mean <= 1.05
        why: list[Part] = [("stage2-split.none-hurt", {})]
        if whole:
            why.append(("stage2-split.one-group", {}))
        why += evidence
        if ev is not None and ev.hurts and "aggregation" not in ev.behaviors:
            return _finding(PARTLY, ours, *why, ("stage2-split.others-split", {}))
        if ev is not None and ev.hurts:
            return _finding(PARTLY, ours, *why, ("stage2-split.elsewhere", {}))
        return _finding(NOT, ours, *why)
    if worst == "A1":
        return _finding(REPRODUCED, ours, ("stage2-split.reproduced", {}), *evidence)
    return _finding(PARTLY, ours, ("stage2-split.other-worst", {"worst": BEHAVIORS[worst]}), *evidence)


# ---- size x radius ----------------------------------------------------------------------------------

def judge_size_radius(results: dict[str, Result]) -> Finding:
    runs = results["size-radius"].runs
    radii = sorted({r.params["network.radius_m"] for r in runs})
    sizes = sorted({r.params["robots.count"] for r in runs})
    r_stats = {x: pooled(runs, delta_or_end_s, network__radius_m=x) for x in radii}
    n_stats = {x: pooled(runs, delta_or_end_s, robots__count=x) for x in sizes}
    by_r = {x: st.mean for x, st in r_stats.items()}
    by_n = {x: st.mean for x, st in n_stats.items()}
    done = {x: pooled(runs, concluded_fraction, robots__count=x).mean for x in sizes}
    stacks = sorted({stack_of(r) for r in runs})
    wide = [r for r in runs if r.params["network.radius_m"] == radii[-1]]
    at_widest = _list(stacks, lambda st: f"{st} (s) " + "/".join(
        f"{Mean(pooled([r for r in wide if stack_of(r) == st], delta_or_end_s, robots__count=n))}" for n in sizes))
    ours = [("size-radius.ours", {
        "by_radius": _list(r_stats.items(), lambda kv: f"{kv[0]} m {Mean(kv[1])}"),
        "by_size": _list(n_stats.items(), lambda kv: f"{kv[0]} robots {Mean(kv[1])} ({100 * done[kv[0]]:.0f}% concluded)"),
        "widest": radii[-1], "sizes": "/".join(str(n) for n in sizes), "at_widest": at_widest})]
    radius_helps = by_r[radii[-1]] < by_r[radii[0]]
    size_helps = by_n[sizes[-1]] < by_n[sizes[0]]
    narrow = [r for r in runs if r.params["network.radius_m"] == radii[0]]
    groups = {n: pooled(narrow, groups_mean, robots__count=n).mean for n in sizes}
    why_size: list[Part] = []
    if all(math.isfinite(g) for g in groups.values()):
        why_size.append(("size-radius.groups", {"narrowest": radii[0], "groups": "/".join(f"{g:.1f}" for g in groups.values()),
                                                "largest": sizes[-1], "never_percent": 100 * (1 - done[sizes[-1]])}))
    if radius_helps and size_helps:
        return _finding(REPRODUCED, ours, ("size-radius.reproduced", {}))
    if radius_helps:
        return _finding(PARTLY, ours, ("size-radius.radius", {}), *why_size)
    if size_helps:
        return _finding(PARTLY, ours, ("size-radius.size", {}))
    return _finding(NOT, ours, ("size-radius.not", {}), *why_size)


# ---- switching --------------------------------------------------------------------------------------

def judge_switching(results: dict[str, Result]) -> Finding:
    runs = results["switching"].runs
    m = MEASURES["switching"]
    stats = {s: [pooled(runs, m[f"delta_switch_{k}"].fn, protocol__stack=s) for k in (1, 2)]
             for s in ("pure_sh", "esb", "esi")}
    vals = {s: [st.mean for st in v] for s, v in stats.items()}
    made = {s: [pooled(runs, m[f"switched_{k}"].fn, protocol__stack=s).mean for k in (1, 2)] for s in vals}
    text = "; ".join(f"{s} (s) {Mean(a)} and {Mean(b)}" for s, (a, b) in stats.items())
    short = [f"{s} {100 * a:.0f}%/{100 * b:.0f}%" for s, (a, b) in made.items() if min(a, b) < 1]
    ours_text = text + (" " + fill([("switching.ours-short", {"short": ", ".join(short)})]) if short else "")
    pure, esb, esi = vals["pure_sh"], vals["esb"], vals["esi"]

    def found(verdict: str, name: str) -> Finding:
        return Finding(verdict, (), ((name, {}),), ours_text)

    if not all(math.isfinite(x) for v in vals.values() for x in v):
        return found(NOT, "switching.never")
    ordered = all(p > max(b, i) for p, b, i in zip(pure, esb, esi))
    if max(esb) < 1 and max(esi) < 5 and min(pure) > 5 and ordered and not short:
        return found(REPRODUCED, "switching.reproduced")
    if ordered and max(esb) < 1 and max(esi) < 5 and short:
        return found(PARTLY, "switching.split-swarm")
    if ordered:
        return found(PARTLY, "switching.ordered")
    return found(NOT, "switching.not")


# ---- anomaly ----------------------------------------------------------------------------------------

def judge_anomaly(name: str, diagnostic: str | None = None) -> Callable[[dict[str, Result]], Finding]:
    """The judge of an anomaly claim over experiment ``name`` (``diagnostic``: its oracle counterpart)."""

    def judge(results: dict[str, Result]) -> Finding:
        runs = results[name].runs
        bad = mean_se(anomaly_final(r, True) for r in runs)
        good = mean_se(anomaly_final(r, False) for r in runs)
        ours = [("anomaly.ours", {"bad": Mean(bad), "good": Mean(good)})]
        if not math.isfinite(bad.mean):
            return _finding(NOT, ours, ("anomaly.no-beliefs", {}))
        if bad.mean > 0.5 and bad.mean > good.mean + 0.2:
            return _finding(REPRODUCED, ours, ("anomaly.reproduced", {}))
        if bad.mean > good.mean:
            return _finding(PARTLY, ours, ("anomaly.partly", {}))
        own = mean_se(anomalous_belief(r) for r in runs)
        why: list[Part] = [("anomaly.agrees", {"own_p": Num(own.mean)})]
        diag = results.get(diagnostic) if diagnostic else None
        if diag is not None and diag.runs:
            why.append(("anomaly.diagnostic", {"diag_bad": Num(mean_se(anomaly_final(r, True) for r in diag.runs).mean),
                                               "diag_good": Num(mean_se(anomaly_final(r, False) for r in diag.runs).mean)}))
        return _finding(NOT, ours, *why)

    return judge


CLAIMS: list[Claim] = [
    Claim("sbc", "SBC > 95% accuracy on held-out test data; TCN best of the six architectures", "> 95%, TCN best", (),
          judge_sbc, rules=()),
    Claim("stage1", "Stage 1: Sample-and-Hold has the lowest belief-formation delay against t_GT; Averaging next",
          "S&H < Averaging < others", ("stage1",), judge_stage1, ("stage1-tuned", "stage1-ewma-first")),
    Claim("stage2-bound", "Stage 2: ESB and ESI < 5 s sync delay on every behavior; < 1 s average in simulation",
          "< 5 s each, < 1 s average", ("stage2",), judge_stage2_bound),
    Claim("stage2-pure", "Agreement-only methods > 10 s sync delay", "> 10 s", ("stage2",), judge_stage2_pure),
    Claim("stage2-messages", "ESI needs the fewest messages; ESB synchronizes tightest at a higher message cost",
          "ESI fewest msgs, ESB lowest Delta", ("stage2",), judge_stage2_messages),
    Claim("stage2-split", "Aggregation can split into groups out of range of each other, which hurts ESI",
          "qualitative", ("stage2",), judge_stage2_split, ("size-radius",)),
    Claim("size-radius", "Larger radius and larger swarm (5, 8, 16 robots; the paper's SBC trained on 8, the bundled one on 4 to 16) improve synchronization",
          "qualitative", ("size-radius",), judge_size_radius),
    Claim("switching", "Behavior switching C1 -> A1 -> D1, sync delay per switch",
          "PureSH 18.0, 26.0 s; ESB 0.093, 0.093 s; ESI 1.99, 0.0 s", ("switching",), judge_switching),
    Claim("anomaly-halted", "Anomaly scenario 1: a halted robot among dispersing ones sees its anomaly likelihood rise",
          "rises over time", ("anomaly-halted",), judge_anomaly("anomaly-halted", "anomaly-halted-oracle"),
          ("anomaly-halted-oracle",), rules=RULE_SETS[:1]),
    Claim("anomaly-controller", "Anomaly scenario 2: two robots on a different controller see their anomaly likelihood rise",
          "rises over time", ("anomaly-controller",), judge_anomaly("anomaly-controller"), rules=RULE_SETS[:1]),
]


def with_rules(results: dict[str, Result], rules: str) -> dict[str, Result]:
    """``results`` with each experiment's runs narrowed to those of rule set ``rules``."""
    return {name: replace(res, runs=[r for r in res.runs if rules_of(r) == rules]) for name, res in results.items()}


def _judge(claim: Claim, results: dict[str, Result]) -> Verdict:
    missing = [n for n in claim.needs if n not in results or not results[n].runs]
    if missing:
        return Finding(NOT_RUN, (), (("not-run", {"missing": ", ".join(missing)}),), "-").render()
    try:
        return claim.judge(results).render()
    except (KeyError, IndexError, ValueError, ZeroDivisionError) as exc:
        error = f"{type(exc).__name__}: {exc}"
        return Finding(NOT, (), (("cannot-score", {"error": error}),), "-").render()


def judge_all(results: dict[str, Result]) -> list[tuple[Claim, str, Verdict]]:
    """Every claim, under each of its rule sets, with its verdict (rule set "-" for a claim judged once);
    a claim whose experiments were not run under a rule set (or have no runs) is 'not run' there."""
    out = []
    by_rules = {rules: with_rules(results, rules) for rules in RULE_SETS}
    for claim in CLAIMS:
        if not claim.rules:
            out.append((claim, "-", _judge(claim, results)))
            continue
        for rules in claim.rules:
            out.append((claim, rules, _judge(claim, by_rules[rules])))
    return out


VERDICT_POINTS = {REPRODUCED: 2, PARTLY: 1, NOT: 0}
PAPER_SWITCHING = {"pure_sh": (18.0, 26.0), "esb": (0.093, 0.093), "esi": (1.99, 0.0)}  #: s, REFERENCE.md


def switching_distance(results: dict[str, Result]) -> Stat:
    """Mean over the paper's non-zero switch delays of |log10(ours / paper)| (0: the paper's numbers;
    1: a factor of ten off); our delays are the pooled means of ``results["switching"]``."""
    sw = results.get("switching")
    if sw is None or not sw.runs:
        return mean_se([])
    m = MEASURES["switching"]
    logs = []
    for stack, paper in PAPER_SWITCHING.items():
        for k, want in zip((1, 2), paper):
            got = pooled(sw.runs, m[f"delta_switch_{k}"].fn, protocol__stack=stack).mean
            if want > 0 and math.isfinite(got) and got > 0:
                logs.append(abs(math.log10(got / want)))
    return mean_se(logs)


def compare_rules(results: dict[str, Result], verdicts: list[tuple[Claim, str, Verdict]]) -> str:
    """Which rule set explains the paper's numbers better, with the evidence: verdicts of the claims judged
    under both (their points: 2 reproduced, 1 partly), and how far the switching delays are from the paper's."""
    both = [c.key for c in CLAIMS if len(c.rules) > 1]
    judged = {rules: {c.key: v.verdict for c, r, v in verdicts if r == rules and c.key in both} for rules in RULE_SETS}
    ran = [rules for rules in RULE_SETS if any(v != NOT_RUN for v in judged[rules].values())]
    if len(ran) < 2:
        return fill([("rules.one", {"which": fill([(f"rules.{ran[0]}" if ran else "rules.ours", {})])})])
    keys = [k for k in both if all(judged[r][k] != NOT_RUN for r in ran)]
    score = {r: sum(VERDICT_POINTS.get(judged[r][k], 0) for k in keys) for r in ran}
    counts = {r: "/".join(str(sum(judged[r][k] == v for k in keys)) for v in (REPRODUCED, PARTLY, NOT)) for r in ran}
    dist = {r: switching_distance(with_rules(results, r)) for r in ran}
    name = {r: fill([(f"rules.{r}", {})]) for r in ran}
    text = fill([("rules.compare", {
        "claims": ", ".join(keys) or "none",
        "counts": "; ".join(f"{name[r]} {counts[r]}" for r in ran),
        "scores": "; ".join(f"{name[r]} {score[r]}" for r in ran),
        "switching": "; ".join(f"{name[r]} {Mean(dist[r]):.2f}" for r in ran)})])
    ours, authors = ran[0], ran[1]
    d_ours, d_auth = dist[ours].mean, dist[authors].mean
    if score[ours] == score[authors] and not (math.isfinite(d_ours) and math.isfinite(d_auth) and d_ours != d_auth):
        return text + " " + fill([("rules.tie", {"score": score[ours]})])
    if score[ours] != score[authors]:
        better = ours if score[ours] > score[authors] else authors
        b_score, w_score = f"score {score[better]}", f"{score[authors if better == ours else ours]}"
    else:
        better = ours if d_ours < d_auth else authors
        b_score = f"equal scores; switching distance {dist[better].mean:.2f}"
        w_score = f"{dist[authors if better == ours else ours].mean:.2f}"
    b = name[better]
    return text + " " + fill([("rules.better", {"better": b[0].upper() + b[1:], "better_score": b_score,
                                                "worse_score": w_score})])
