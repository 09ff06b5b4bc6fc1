"""``report.md`` and PNG figures (matplotlib Agg) from the results of the paper's experiments.

One figure per experiment, mirroring the paper's: Stage-1 delay per strategy x behavior, Stage-2 Delta
and messages per method x behavior, Delta per radius x size, Delta per switch, anomaly likelihood over
time per robot, and Delta/messages against the network parameter for our own experiments. Bars and
points are means over seeds, each labelled with its n, with standard-error whiskers where n > 1; every
x axis is labelled.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from .claims import Verdict, compare_rules, judge_all
from .measures import MEASURES, RULE_SETS, anomalous_robots, anomaly_series, delta_or_end_s, functions, rules_of, stack_of
from .runner import Result
from .stats import EMPTY, Stat, label, table


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _yerr(stats: list[Stat]) -> list[float] | None:
    """Standard-error whiskers where a mean has n > 1 (one run has no spread to show); None if none has."""
    ses = [s.se if s.n > 1 and s.se is not None and np.isfinite(s.se) else 0.0 for s in stats]
    return ses if any(ses) else None


def _n_labels(ax, xs, stats: list[Stat]) -> None:
    """Write each bar's or point's n just above it."""
    for x, st in zip(xs, stats):
        if st.n and st.mean is not None and np.isfinite(st.mean):
            ax.annotate(f"n={st.n}", (x, st.mean), textcoords="offset points", xytext=(0, 3), ha="center",
                        fontsize=6, color="0.3")


def _bars(ax, groups: list[str], series: dict[str, list[Stat]], ylabel: str, xlabel: str) -> None:
    """Grouped bars: one group per x label, one bar per series, mean with s.e. whiskers (n > 1), n written."""
    width = 0.8 / max(len(series), 1)
    x = np.arange(len(groups))
    for k, (name, stats) in enumerate(series.items()):
        means = [s.mean if s.n else np.nan for s in stats]
        xs = x + (k - (len(series) - 1) / 2) * width
        yerr = _yerr(stats)
        ax.bar(xs, means, width, yerr=yerr, capsize=3 if yerr else 0, label=name)
        _n_labels(ax, xs, stats)
    ax.set_xticks(x, groups)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)


def _two_key(res: Result, measure: str) -> tuple[list[str], dict[str, list[Stat]]]:
    """Bars for the measure with id ``measure``: groups along the second varied key, one series per value
    of the first (e.g. behaviors x stacks); further keys are pooled."""
    keys = res.sweep.param_keys[:2]
    tab = table(res.runs, keys, {measure: MEASURES[res.experiment.figure][measure].fn})
    if len(keys) < 2:
        return [res.experiment.name], {(label(g[0]) if g else "all"): [v[measure]] for g, v in tab.items()}
    xs = list(dict.fromkeys(g[1] for g in tab))
    series = list(dict.fromkeys(g[0] for g in tab))
    return [label(x) for x in xs], {label(s): [tab[(s, x)][measure] if (s, x) in tab else EMPTY for x in xs]
                                    for s in series}


def figure(res: Result, out: Path) -> Path | None:
    """Draw the experiment's figure to ``out`` (PNG); None when it has no runs."""
    fig = draw_figure(res)
    if fig is None:
        return None
    plt = _plt()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _rule_sets(res: Result) -> list[str]:
    """The rule sets among the experiment's runs, ours first."""
    found = {rules_of(r) for r in res.runs}
    return [r for r in RULE_SETS if r in found] + sorted(found - set(RULE_SETS))


def draw_figure(res: Result):
    """The experiment's matplotlib Figure, or None when it has no runs (or, for anomaly, no kept run
    directory). Runs of several rule sets get one figure each, stacked, titled by the rule set."""
    if not res.runs:
        return None
    plt = _plt()
    kind = res.experiment.figure
    if kind == "anomaly":
        return _anomaly_figure(res, plt)
    rule_sets = _rule_sets(res)
    w, h = _size(res)
    if len(rule_sets) <= 1:
        fig = plt.figure(figsize=(w, h))
        _one_figure(res, fig, "")
        fig.tight_layout()
        return fig
    fig = plt.figure(figsize=(w, h * len(rule_sets) + 0.3), layout="constrained")
    for sub, rules in zip(fig.subfigures(len(rule_sets), 1), rule_sets):
        _one_figure(replace(res, runs=[r for r in res.runs if rules_of(r) == rules]), sub, f" (rules: {rules})",
                    note=False)
    fig.supxlabel(NOTE, fontsize=7, color="0.35", ha="right", x=0.99)
    return fig


def _size(res: Result) -> tuple[float, float]:
    """The figure size (inches) of one rule set's panels."""
    kind = res.experiment.figure
    if kind == "switching":
        return 6, 3.5
    if kind == "size_radius":
        return 4.5 * len({stack_of(r) for r in res.runs}), 6
    return 5.5 * (1 if kind == "stage1" else 2), 3.5


NOTE = ("n: runs per mean; whiskers: standard error (none where n = 1); Delta of a censored run (some robot "
        "never concluded): that robot at the end of the run")


def _one_figure(res: Result, fig, suffix: str, note: bool = True) -> None:
    """Draw one rule set's panels of the experiment on ``fig`` (a Figure or SubFigure)."""
    kind = res.experiment.figure
    if kind == "switching":
        ax = fig.subplots()
        tab = table(res.runs, ["protocol.stack"], functions(MEASURES["switching"]))
        stacks = [g[0] for g in tab]
        _bars(ax, stacks, {f"switch {k}": [tab[(s,)][f"delta_switch_{k}"] for s in stacks] for k in (1, 2)},
              "Delta per switch (s)", "protocol stack")
        ax.set_yscale("symlog", linthresh=0.1)
    elif kind == "size_radius":
        stacks = list(dict.fromkeys(stack_of(r) for r in res.runs))
        axes = fig.subplots(2, len(stacks), squeeze=False)
        msgs = MEASURES["stage2"]["msgs_until_conv"]
        measures = {"delta_or_end": delta_or_end_s, msgs.id: msgs.fn}
        for col, stack in enumerate(stacks):
            mine = [r for r in res.runs if stack_of(r) == stack]
            tab = table(mine, ["robots.count", "network.radius_m"], measures)
            for row, m in enumerate(measures):
                ax = axes[row][col]
                for n in dict.fromkeys(g[0] for g in tab):
                    pts = [(g[1], v[m]) for g, v in tab.items() if g[0] == n]
                    yerr = _yerr([p[1] for p in pts])
                    ax.errorbar([p[0] for p in pts], [p[1].mean for p in pts], yerr=yerr,
                                marker="o", capsize=3 if yerr else 0, label=f"{n} robots")
                    _n_labels(ax, [p[0] for p in pts], [p[1] for p in pts])
                ax.set_title(stack, fontsize=9)
                ax.set_xlabel("radio radius (m)")
                ax.set_ylabel(msgs.label if row else "Delta (s; censored: to the end)")
                ax.legend(fontsize=8)
                ax.grid(alpha=0.3)
    else:
        measures = ["formation_error"] if kind == "stage1" else ["delta", "msgs_until_conv"]
        axes = fig.subplots(1, len(measures), squeeze=False)
        keys = res.sweep.param_keys[:2]
        xlabel = keys[1] if len(keys) >= 2 else "experiment"
        for ax, m in zip(axes[0], measures):
            groups, series = _two_key(res, m)
            _bars(ax, groups, series, MEASURES[kind][m].label, xlabel)
    fig.suptitle(res.experiment.title + suffix, fontsize=10)
    if note:
        fig.text(0.99, 0.005, NOTE, ha="right", va="bottom", fontsize=7, color="0.35")


def _anomaly_figure(res: Result, plt):
    runs = [r for r in res.runs if r.dir is not None]
    if not runs:
        return None
    fig, axes = plt.subplots(1, len(runs), figsize=(5.5 * len(runs), 3.5), squeeze=False)
    for ax, run in zip(axes[0], runs):
        centres, series = anomaly_series(run.dir)
        bad = set(anomalous_robots(run.scenario))
        for robot, values in series.items():
            ax.plot(centres, values, lw=2.2 if robot in bad else 0.9, color=None if robot in bad else "0.6",
                    label=f"robot {robot} (anomalous)" if robot in bad else None)
        ax.set_title(f"{run.params.get('protocol.stack', '')}, seed {run.record['seed']}", fontsize=9)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("anomaly likelihood")
        ax.set_ylim(-0.02, 1.02)
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(res.experiment.title + " (grey: normal robots)", fontsize=10)
    fig.tight_layout()
    return fig


def _shown(path: Path) -> str:
    """``path`` relative to the working directory when it lies below it."""
    try:
        return str(Path(path).resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def markdown_table(res: Result) -> list[str]:
    """One row per group of varied parameters: n runs and every measure's mean ± s.e."""
    keys = list(res.experiment.group) or res.sweep.param_keys
    measures = MEASURES[res.experiment.figure]
    tab = table(res.runs, keys, functions(measures))
    head = keys + ["runs"] + [m.label for m in measures.values()]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for g, stats in tab.items():
        n = max(s.n for s in stats.values()) if stats else 0
        lines.append("| " + " | ".join([_cell(label(v)) for v in g] + [str(n)] +
                                       [_stat_cell(s, measures[m], n) for m, s in stats.items()]) + " |")
    return lines


def _stat_cell(stat: Stat, measure, runs: int) -> str:
    """A table cell: a count measure as "k/n", a mean as "mean ± s.e.", with its n where it is not the row's."""
    if measure.count:
        return f"{round(stat.mean * stat.n)}/{stat.n}" if stat.n else "n/a"
    text = stat.fmt(measure.digits)
    return text + (f" (n={stat.n})" if stat.n and stat.n != runs else "")


def _version_warning(versions: list[str]) -> list[str]:
    """Lines saying loudly that the runs come from several code versions, or from uncommitted code."""
    out = []
    if len(versions) > 1:
        out.append(f"**WARNING: the runs come from {len(versions)} code versions ({', '.join(versions)}); numbers "
                   "from different versions are pooled below. Rerun from one clean commit.**")
    dirty = [v for v in versions if v.endswith(".dirty")]
    if dirty:
        out.append(f"**WARNING: runs by uncommitted code ({', '.join(dirty)}): the version does not identify "
                   "the code that made them.**")
    return out + ([""] if out else [])


def write_report(results: dict[str, Result], out_dir: str | Path, *, quick: bool, wall_s: float,
                 code_version: str, where: str) -> Path:
    """Write ``out_dir/report.md`` and ``out_dir/figures/*.png``; returns the report's path."""
    out = Path(out_dir)
    figs = out / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    verdicts: list[tuple[Any, str, Verdict]] = judge_all(results)
    versions = sorted({str(run.record.get("code_version")) for r in results.values() for run in r.runs})
    lines = [
        "# SyncSBC: reproduction report", "",
        f"Mode: **{'quick' if quick else 'full'}**"
        + (" (every experiment shrunk to fit CI: one seed, oracle classifier where the bundled TCN is slow, "
           "fewer grid points; numbers are a smoke check, not the reproduction)" if quick else "") + ".",
        f"Report by code {code_version}; runs by {', '.join(versions) or '-'}; "
        f"{sum(len(r.runs) for r in results.values())} runs, whose own wall times sum to "
        f"{sum(run.record.get('wall_time_s', 0.0) for r in results.values() for run in r.runs):.0f} s; this invocation "
        f"took {wall_s:.0f} s on {where} (runs already in the stores are not rerun).",
        "Rerun: `syncsbc reproduce" + (" --quick" if quick else "") + "` (docs/reproduce.md).", "",
    ] + _version_warning(versions) + [
        "## Claims", "",
        "Each claim is judged under each rule set it was run with (`protocol.rules`: ours, or the authors' "
        "code rule for rule; docs/protocols.md), from that rule set's runs alone.", "",
        "| claim | paper | rules | measured | verdict | why |", "|---|---|---|---|---|---|",
    ]
    for claim, rules, v in verdicts:
        lines.append(f"| {_cell(claim.text)} | {_cell(claim.paper)} | {rules} | {_cell(v.ours)} | **{v.verdict}** "
                     f"| {_cell(v.why)} |")
    lines += ["", "## Which rule set explains the paper's numbers", "", compare_rules(results, verdicts)]
    for section, paper in (("Paper experiments", True), ("Beyond the paper", False)):
        chosen = [r for r in results.values() if r.experiment.paper == paper]
        if not chosen:
            continue
        lines += ["", f"## {section}"]
        for res in chosen:
            exp = res.experiment
            lines += ["", f"### {exp.title}", ""] + ([exp.about, ""] if exp.about else []) + [
                      f"Sweep `scenarios/paper/{exp.file}`, {len(res.runs)} of {len(res.sweep.specs)} runs finished"
                      + (f", {res.failures} raised" if res.failures else "") + f"; store `{_shown(res.store)}`.", ""]
            lines += markdown_table(res)
            png = figure(res, figs / f"{exp.name}.png")
            if png is not None:
                lines += ["", f"![{exp.title}](figures/{png.name})"]
    lines += ["", "Means over seeds ± standard error (s.d./sqrt(n)); a single run shows its value. `runs` counts "
              "the runs with a value (a cell whose n differs says so): a run whose metrics never entered the "
              "bands has no t_GT, and so no delay against it. Delta has one definition in tables, figures "
              "and claims: a run in which some robot never concluded is censored (`censored` counts them) "
              "and that robot counts at the end of the run, so its Delta is a lower bound; a run in which "
              "no robot concluded scores t_end - t_GT. The authors' measure (columns so named) takes each "
              "robot's latest conclusion, drops the robots not concluded at the end (n/a: none left) and "
              "counts each robot's messages until it concluded. Per-run values: each store's summary.csv "
              "and results.jsonl.", ""]
    path = out / "report.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path

