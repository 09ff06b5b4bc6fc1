"""``report.md`` and PNG figures (matplotlib Agg) from the results of the paper's experiments.

One figure per experiment, mirroring the paper's: Stage-1 delay per strategy x behavior, Stage-2 Delta
and messages per method x behavior, Delta per radius x size, Delta per switch, anomaly likelihood over
time per robot, and Delta/messages against the network parameter for our own experiments. Bars and
points are means over seeds, each labelled with its n, with standard-error whiskers where n > 1; every
x axis is labelled.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .claims import Verdict, judge_all
from .measures import MEASURES, anomalous_robots, anomaly_series, delta_or_end_s, functions, stack_of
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


def draw_figure(res: Result):
    """The experiment's matplotlib Figure, or None when it has no runs (or, for anomaly, no kept run directory)."""
    if not res.runs:
        return None
    plt = _plt()
    kind = res.experiment.figure
    if kind == "anomaly":
        return _anomaly_figure(res, plt)
    if kind == "switching":
        fig, ax = plt.subplots(figsize=(6, 3.5))
        tab = table(res.runs, ["protocol.stack"], functions(MEASURES["switching"]))
        stacks = [g[0] for g in tab]
        _bars(ax, stacks, {f"switch {k}": [tab[(s,)][f"delta_switch_{k}"] for s in stacks] for k in (1, 2)},
              "Delta per switch (s)", "protocol stack")
        ax.set_yscale("symlog", linthresh=0.1)
    elif kind == "size_radius":
        stacks = list(dict.fromkeys(stack_of(r) for r in res.runs))
        fig, axes = plt.subplots(2, len(stacks), figsize=(4.5 * len(stacks), 6), squeeze=False)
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
                ax.set_ylabel(msgs.label if row else "Delta (s; never concluded: to the end)")
                ax.legend(fontsize=8)
                ax.grid(alpha=0.3)
    else:
        measures = ["formation_error"] if kind == "stage1" else ["delta", "msgs_until_conv"]
        fig, axes = plt.subplots(1, len(measures), figsize=(5.5 * len(measures), 3.5), squeeze=False)
        keys = res.sweep.param_keys[:2]
        xlabel = keys[1] if len(keys) >= 2 else "experiment"
        for ax, m in zip(axes[0], measures):
            groups, series = _two_key(res, m)
            _bars(ax, groups, series, MEASURES[kind][m].label, xlabel)
    fig.suptitle(res.experiment.title, fontsize=10)
    fig.text(0.99, 0.005, "n: runs per mean; whiskers: standard error (none where n = 1)", ha="right", va="bottom",
             fontsize=7, color="0.35")
    fig.tight_layout()
    return fig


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
                                       [s.fmt(measures[m].digits) for m, s in stats.items()]) + " |")
    return lines


def write_report(results: dict[str, Result], out_dir: str | Path, *, quick: bool, wall_s: float,
                 code_version: str, where: str) -> Path:
    """Write ``out_dir/report.md`` and ``out_dir/figures/*.png``; returns the report's path."""
    out = Path(out_dir)
    figs = out / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    verdicts: list[tuple[Any, Verdict]] = judge_all(results)
    lines = [
        "# SyncSBC: reproduction report", "",
        f"Mode: **{'quick' if quick else 'full'}**"
        + (" (every experiment shrunk to fit CI: one seed, oracle classifier where the bundled TCN is slow, "
           "fewer grid points; numbers are a smoke check, not the reproduction)" if quick else "") + ".",
        f"Report by code {code_version}; runs by "
        f"{', '.join(sorted({str(run.record.get('code_version')) for r in results.values() for run in r.runs})) or '-'}; "
        f"{sum(len(r.runs) for r in results.values())} runs, whose own wall times sum to "
        f"{sum(run.record.get('wall_time_s', 0.0) for r in results.values() for run in r.runs):.0f} s; this invocation "
        f"took {wall_s:.0f} s on {where} (runs already in the stores are not rerun).",
        "Rerun: `syncsbc reproduce" + (" --quick" if quick else "") + "` (docs/reproduce.md).", "",
        "## Claims", "",
        "| claim | paper | ours | verdict | why |", "|---|---|---|---|---|",
    ]
    for claim, v in verdicts:
        lines.append(f"| {_cell(claim.text)} | {_cell(claim.paper)} | {_cell(v.ours)} | **{v.verdict}** | {_cell(v.why)} |")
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
              "the runs with a value: a run whose metrics never entered the bands has no t_GT, and so no "
              "delay against it. Delta counts robots that never concluded at the end of the run (a lower "
              "bound); n/a means no robot concluded. Per-run values: each store's summary.csv and "
              "results.jsonl.", ""]
    path = out / "report.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path

