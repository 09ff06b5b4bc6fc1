"""The experiment figures: every x axis labelled, n written on every bar, no whiskers for n = 1."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

from syncsbc.experiments import measures, registry, runner
from syncsbc.experiments.report import draw_figure


def _run(stack, behavior, delta, seed=0):
    summary = {"t_gt_s": 20.0, "sync": {"delta_s": delta, "n_robots": 8, "concluded": 8,
                                        "messages_until_convergence": {"gossip": 40}}}
    return measures.Run({"params": {"protocol.stack": stack, "behavior.schedule.0.controller": behavior},
                         "summary": summary, "seed": seed}, {"duration_s": 120}, None)


def _result(runs):
    sweep = SimpleNamespace(param_keys=["protocol.stack", "behavior.schedule.0.controller"])
    return runner.Result(registry.EXPERIMENTS["stage2"], sweep, Path("."), runs)


def _errorbars(fig):
    return [c for ax in fig.axes for c in ax.containers if getattr(c, "errorbar", None) is not None and c.errorbar.lines[2]]


def test_one_run_per_bar_has_no_whiskers_and_says_n_1():
    fig = draw_figure(_result([_run("esb", "A1", 1.0), _run("esi", "A1", 2.0)]))
    for ax in fig.axes:
        assert ax.get_xlabel() == "behavior.schedule.0.controller"
    texts = [t.get_text() for ax in fig.axes for t in ax.texts]
    assert texts.count("n=1") >= 2
    assert not _errorbars(fig)


def test_several_runs_per_bar_get_whiskers_and_their_n():
    runs = [_run("esb", "A1", d, seed=i) for i, d in enumerate((1.0, 2.0, 3.0))] + [_run("esi", "A1", 2.0)]
    fig = draw_figure(_result(runs))
    texts = [t.get_text() for ax in fig.axes for t in ax.texts]
    assert "n=3" in texts and "n=1" in texts
    assert _errorbars(fig)
    assert any("n: runs per mean" in t.get_text() for t in fig.texts)


def test_two_rule_sets_get_one_titled_part_each():
    runs = [_run("esb", "A1", 1.0), _run("esi", "A1", 2.0)]
    authors = [_run("esb", "A1", 5.0), _run("esi", "A1", 6.0)]
    for r in authors:
        r.params["protocol.rules"] = "authors"
    fig = draw_figure(_result(runs + authors))
    titles = [sub.get_suptitle() for sub in fig.subfigs]
    assert titles == [f"Stage 2: sync delay and messages (rules: {r})" for r in ("ours", "authors")]
    delta = [ax for ax in fig.axes if ax.get_ylabel().startswith("Delta")]
    heights = [sorted(round(b.get_height(), 3) for c in ax.containers for b in c.patches) for ax in delta]
    assert heights == [[1.0, 2.0], [5.0, 6.0]]  # each part draws only its own rule set's runs
