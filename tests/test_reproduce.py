"""syncsbc reproduce: measures, aggregation, claim rules, and a quick reproduce end to end."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from syncsbc.cli import main
from syncsbc.experiments import claims, measures, registry, runner, stats
from syncsbc.measure.summary import Summary


def _verdict(judge, results):
    return judge(results).render()


def _run(params, summary, scenario=None, d=None):
    return measures.Run({"params": params, "summary": summary, "seed": 0}, scenario or {}, d)


def test_every_experiment_file_expands_full_and_quick():
    for exp in registry.EXPERIMENTS.values():
        full, quick = registry.build_sweep(exp), registry.build_sweep(exp, quick=True)
        assert 0 < len(quick.specs) <= len(full.specs), exp.name
        if exp.quick.set.get("classifier.model") == "oracle":
            assert all(s.scenario["classifier"]["model"] == "oracle" for s in quick.specs)


def test_every_claim_names_known_experiments():
    for claim in claims.CLAIMS:
        assert all(n in registry.EXPERIMENTS for n in claim.needs + claim.optional), claim.key


def test_mean_se_ignores_nan_and_uses_sample_sd():
    st = stats.mean_se([1.0, 3.0, float("nan"), None])
    assert st.n == 2 and st.mean == 2.0
    assert math.isclose(st.se, math.sqrt(2.0) / math.sqrt(2.0))
    assert stats.mean_se([5.0]).se == 0.0
    assert stats.mean_se([]).n == 0


def test_switch_deltas_per_step_and_censoring():
    summary = {
        "sync": {"n_robots": 3},
        "segments": [{"end_s": 50.0}, {"end_s": 90.0}, {"end_s": 100.0}],
        "switches": [{"time_s": 50.0, "robot": 0, "step": 1}, {"time_s": 50.5, "robot": 1, "step": 1},
                     {"time_s": 52.0, "robot": 2, "step": 1}, {"time_s": 90.0, "robot": 0, "step": 2},
                     {"time_s": 91.0, "robot": 1, "step": 2}],
    }
    d1, d2 = measures.switch_deltas(Summary.from_json(summary), 3)
    assert d1 == pytest.approx(2.0)
    assert d2 == pytest.approx(10.0)  # robot 2 never switched: it enters at the end (100 s)
    assert measures.switched_fraction(Summary.from_json(summary), 2) == pytest.approx(2 / 3)
    assert math.isnan(measures.switch_deltas(Summary.from_json(dict(summary, switches=[])), 2)[0])


def test_anomaly_series_and_final(tmp_path):
    rows = ["time_s,robot,anomaly"]
    for k in range(100):
        t = k * 1.0
        rows.append(f"{t},0,{min(1.0, t / 50):.3f}")
        rows.append(f"{t},1,0.0")
    (tmp_path / "beliefs.csv").write_text("\n".join(rows) + "\n")
    centres, series = measures.anomaly_series(tmp_path, bin_s=10.0)
    assert len(centres) == 10 and set(series) == {0, 1}
    assert series[0][0] == pytest.approx(0.09, abs=1e-3) and series[0][-1] == pytest.approx(1.0)
    scenario = {"duration_s": 100, "behavior": {"overrides": [{"robots": [0], "halted": True}]}}
    run = _run({}, {}, scenario, tmp_path)
    assert measures.anomaly_final(run, True) == pytest.approx(1.0)
    assert measures.anomaly_final(run, False) == 0.0
    verdict = _verdict(claims.judge_anomaly("x"), {"x": runner.Result(None, None, tmp_path, [run])})
    assert verdict.verdict == claims.REPRODUCED
    flat = _run({}, {}, {"duration_s": 100, "behavior": {"overrides": [{"robots": [1], "halted": True}]}}, tmp_path)
    assert _verdict(claims.judge_anomaly("x"), {"x": runner.Result(None, None, tmp_path, [flat])}).verdict == claims.NOT


def _stage2(deltas: dict[tuple[str, str], float], msgs: dict[str, int]):
    runs = []
    for (stack, ctrl), d in deltas.items():
        runs.append(_run({"protocol.stack": stack, "behavior.schedule.0.controller": ctrl},
                         {"sync": {"delta_s": d, "messages_until_convergence": {"state": msgs[stack]}, "n_robots": 8,
                                   "concluded": 8}, "messages": {"sent": msgs[stack]}}))
    return {"stage2": runner.Result(registry.EXPERIMENTS["stage2"], None, Path("."), runs)}


def test_stage2_rules_follow_the_numbers():
    good = _stage2({("pure_sh", c): 12.0 for c in "C1 A1 D1".split()}
                   | {("esb", c): 0.2 for c in "C1 A1 D1".split()}
                   | {("esi", c): v for c, v in zip("C1 A1 D1".split(), (0.3, 2.0, 0.4))},
                   {"pure_sh": 1000, "esb": 900, "esi": 400})
    assert _verdict(claims.judge_stage2_bound, good).verdict == claims.REPRODUCED  # ESI averages 0.9 s, every behavior < 5 s
    slow = _stage2({("esb", "C1"): 0.2, ("esi", "C1"): 3.0, ("pure_sh", "C1"): 12.0}, {"pure_sh": 1, "esb": 2, "esi": 3})
    assert _verdict(claims.judge_stage2_bound, slow).verdict == claims.PARTLY
    assert _verdict(claims.judge_stage2_pure, good).verdict == claims.REPRODUCED
    assert _verdict(claims.judge_stage2_messages, good).verdict == claims.REPRODUCED
    assert _verdict(claims.judge_stage2_split, good).verdict == claims.REPRODUCED
    bad = _stage2({(s, c): 6.0 for s in ("pure_sh", "esb", "esi") for c in ("C1", "A1", "D1")},
                  {"pure_sh": 100, "esb": 900, "esi": 400})
    assert _verdict(claims.judge_stage2_bound, bad).verdict == claims.NOT
    assert _verdict(claims.judge_stage2_pure, bad).verdict == claims.NOT
    assert _verdict(claims.judge_stage2_messages, bad).verdict == claims.NOT


def test_claims_not_run_without_their_experiment():
    verdicts = {(c.key, rules): v for c, rules, v in claims.judge_all({})}
    assert verdicts["stage2-bound", "ours"].verdict == claims.NOT_RUN
    assert verdicts["stage2-bound", "authors"].verdict == claims.NOT_RUN
    assert ("anomaly-halted", "authors") not in verdicts and ("sbc", "-") in verdicts
    assert verdicts["sbc", "-"].verdict in (claims.REPRODUCED, claims.PARTLY, claims.NOT)


def test_unknown_experiment_exits_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "nonesuch", "--quick"])
    assert exc.value.code == 2
    assert "unknown experiment nonesuch" in capsys.readouterr().err


def test_quick_reproduce_writes_report_figures_and_claims(tmp_path):
    """The whole `syncsbc reproduce --quick`, as the issue asks CI to run it (a few minutes on 2 cores)."""
    out = tmp_path / "rep"
    names = list(registry.EXPERIMENTS)
    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--quick", "--workers", "2", "--out", str(out), "--quiet"])
    assert exc.value.code == 0
    report = (out / "report.md").read_text()
    for name in names:
        png = out / "figures" / f"{name}.png"
        assert png.is_file() and png.read_bytes()[:4] == b"\x89PNG", name
        assert f"figures/{name}.png" in report
    section = report.split("## Claims", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("| ") and not line.startswith("| claim")]
    assert len(rows) == sum(max(1, len(c.rules)) for c in claims.CLAIMS)
    # both rule sets were run and compared
    assert "| ours |" in section and "| authors |" in section
    assert "explain the paper's numbers better" in report or "Neither rule set explains" in report
    by_text = {c.text: c for c in claims.CLAIMS}
    ran = {c.key for c in claims.CLAIMS if c.needs and set(c.needs) <= set(names)}
    both = {n for n in names if "protocol.rules" in registry.build_sweep(registry.EXPERIMENTS[n], quick=True).param_keys}
    assert {"size-radius", "beyond-100", "beyond-1000"} <= both
    for row in rows:
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", row)[1:-1]]
        claim = by_text[cells[0].replace("\\|", "|")]
        verdict = cells[4].strip("*")
        assert verdict in (claims.REPRODUCED, claims.PARTLY, claims.NOT, claims.NOT_RUN)
        # a claim is run under the authors' rules exactly when all its experiments vary the rule set
        if claim.key in ran and (cells[2] != "authors" or set(claim.needs) <= both):
            assert verdict != claims.NOT_RUN and re.search(r"\d", cells[3]), row
        elif claim.needs:
            assert verdict == claims.NOT_RUN, row
    # a rerun finds every run stored and simulates nothing
    stored = {n: (out / n / "results.jsonl").read_bytes() for n in names}
    with pytest.raises(SystemExit) as exc:
        main(["reproduce", *names, "--quick", "--out", str(out), "--quiet"])
    assert exc.value.code == 0
    assert {n: (out / n / "results.jsonl").read_bytes() for n in names} == stored


def test_architecture_ranking_reads_the_shipped_comparison():
    comparison = claims.architectures()
    ranking = claims.architecture_ranking(comparison)
    assert len(ranking) == 6 and [a for a, _ in ranking] == sorted(comparison["results"], key=lambda a: -comparison["results"][a]["accuracy"])
    assert claims.architecture_ranking({"results": {"tcn": {"accuracy": 0.97}}}) == []
    # the shipped numbers are the ones docs/classifier.md publishes
    doc = (Path(__file__).resolve().parents[1] / "docs" / "classifier.md").read_text(encoding="utf-8")
    for arch, acc in ranking:
        assert re.search(rf"^\| {arch} \| [\d,]+ \| (?:\d+ \| )?\**{acc:.4f}", doc, re.M), arch


def test_claim_texts_fill_every_placeholder():
    """Every text piece a judge can name exists in claims.md, and the sbc judge fills its numbers in."""
    import string

    pieces = claims.texts()
    fields = {name: {f for _, f, _, _ in string.Formatter().parse(text) if f} for name, text in pieces.items()}
    assert "sbc.ours" in pieces and fields["sbc.ours"] == {"accuracy", "best", "best_accuracy"}
    finding = claims.judge_sbc({})
    assert {f for name, _ in finding.ours + finding.why for f in fields[name]} <= set(finding.numbers)
    v = finding.render()
    assert f"{claims.model_card()['test']['accuracy']:.3f}" in v.ours and "{" not in v.ours + v.why


def test_size_radius_counts_a_swarm_that_never_concluded_as_worst():
    def run(n, radius, delta, concluded):
        return _run({"robots.count": n, "network.radius_m": radius},
                    {"t_gt_s": 20.0, "sync": {"delta_s": delta, "n_robots": n, "concluded": concluded}},
                    {"duration_s": 120})
    runs = [run(5, 0.5, 0.2, 5), run(5, 1.2, 0.2, 5), run(16, 0.5, None, 0), run(16, 1.2, 30.0, 12)]
    v = _verdict(claims.judge_size_radius, {"size-radius": runner.Result(None, None, Path("."), runs)})
    assert v.verdict == claims.PARTLY and "a larger radius helps" in v.why  # 0.5 m scores (0.2 + 100) / 2
    assert measures.delta_or_end_s(runs[2]) == 100.0


def test_stage1_judges_tuned_parameters_when_they_were_run():
    def run(stack, delay):
        return _run({}, {"sync": {"t_gt": 10.0, "t_end": 90.0, "formation_delay_s": [delay, delay]}},
                    {"protocol": {"stack": stack}})
    default = [run("sample_hold", 20.0), run("averaging", 25.0), run("entropy", 5.0), run("variance", 30.0)]
    tuned = [run("sample_hold", 2.0), run("averaging", 3.0), run("entropy", 4.0), run("variance", -1.0)]
    only = {"stage1": runner.Result(None, None, Path("."), default)}
    assert _verdict(claims.judge_stage1, only).verdict == claims.NOT
    v = _verdict(claims.judge_stage1, dict(only, **{"stage1-tuned": runner.Result(None, None, Path("."), tuned)}))
    # variance's early belief costs |-1| = 1 s < S&H's 2 s: the rule scores |t_b - t_GT|, early or late
    assert v.verdict == claims.NOT and "variance" in v.why and "tuned" in v.ours
    tuned[3] = run("variance", 9.0)
    v = _verdict(claims.judge_stage1, dict(only, **{"stage1-tuned": runner.Result(None, None, Path("."), tuned)}))
    assert v.verdict == claims.REPRODUCED


def test_stage1_why_names_the_window_and_the_ewma_diagnostic():
    scen = {"protocol": {"stack": "x"}, "classifier": {"window": None}, "sensor": {"rate_hz": 22.0}}

    def run(stack, delay, t_gt=10.0):
        return _run({"protocol.stack": stack}, {"t_gt_s": t_gt, "sync": {"t_gt": t_gt, "t_end": 90.0,
                                                                        "formation_delay_s": [delay, delay]}}, scen)
    default = [run("sample_hold", 20.0), run("averaging", 25.0), run("entropy", 5.0), run("variance", 30.0)]
    first = [run("sample_hold", 6.0), run("averaging", 6.5), run("entropy", 6.0), run("variance", 6.2)]
    v = _verdict(claims.judge_stage1, {"stage1": runner.Result(None, None, Path("."), default),
                       "stage1-ewma-first": runner.Result(None, None, Path("."), first)})
    assert v.verdict == claims.NOT
    assert "27.3 s after boot" in v.why and "after t_GT in 100% of the runs" in v.why
    assert "the order becomes sample_hold 6.0 [n=1]" in v.why and "first prediction: sample_hold 6.0 [n=1]" in v.ours


def test_split_claim_reads_radio_groups_and_size_radius_evidence():
    runs = []
    for stack in ("pure_sh", "esb", "esi"):
        for ctrl, d in (("C1", 0.3), ("A1", 0.4), ("D1", 0.6)):
            runs.append(_run({"protocol.stack": stack, "behavior.schedule.0.controller": ctrl},
                             {"sync": {"delta_s": d, "n_robots": 8, "concluded": 8,
                                       "messages_until_convergence": {"s": 1}}, "messages": {"sent": 1},
                              "groups": {"mean": 1.0 if ctrl != "D1" else 1.5}}))
    sr = [_run({"protocol.stack": "esi", "behavior.schedule.0.controller": "D1", "network.radius_m": 0.3},
               {"t_gt_s": 10.0, "sync": {"delta_s": 9.0, "n_robots": 8, "concluded": 8}, "groups": {"mean": 2.5}},
               {"duration_s": 120}),
          _run({"protocol.stack": "esi", "behavior.schedule.0.controller": "D1", "network.radius_m": 1.2},
               {"t_gt_s": 10.0, "sync": {"delta_s": 1.0, "n_robots": 8, "concluded": 8}, "groups": {"mean": 1.0}},
               {"duration_s": 120})]
    results = {"stage2": runner.Result(None, None, Path("."), runs),
               "size-radius": runner.Result(None, None, Path("."), sr)}
    v = _verdict(claims.judge_stage2_split, results)
    # splitting hurts ESI (9 s against 1 s), but the run that split was dispersing, not aggregating
    assert v.verdict == claims.PARTLY and "one radio group" in v.why and "not aggregating" in v.why
    assert "aggregation 1.00" in v.ours and "dispersal 1.50" in v.ours
    assert "1 ESI runs: dispersal" in v.why and "9.00 [n=1] against 1.00 [n=1]" in v.why
    alone = _verdict(claims.judge_stage2_split, {"stage2": results["stage2"]})
    assert alone.verdict == claims.NOT and "size-radius" not in alone.why


def test_halted_anomaly_why_quotes_own_belief_and_oracle_diagnostic(tmp_path):
    agree, flagged = tmp_path / "agree", tmp_path / "flagged"
    for d, anomaly in ((agree, 0.0), (flagged, 0.9)):
        d.mkdir()
        rows = ["time_s,robot,P_dispersal,anomaly"]
        rows += [f"{t},{r},0.99,{anomaly if r == 3 else 0.0}" for t in range(100) for r in (0, 3)]
        (d / "beliefs.csv").write_text("\n".join(rows) + "\n")
    scen = {"duration_s": 100, "behavior": {"overrides": [{"robots": [3], "halted": True}]}}
    summary = {"behavior": "dispersal"}
    results = {"a": runner.Result(None, None, tmp_path, [_run({}, summary, scen, agree)]),
               "b": runner.Result(None, None, tmp_path, [_run({}, summary, scen, flagged)])}
    v = _verdict(claims.judge_anomaly("a", "b"), results)
    assert v.verdict == claims.NOT and "P = 0.99" in v.why and "ends at 0.90 against 0.00" in v.why


def test_pure_sh_why_quotes_the_belief_spread():
    runs = []
    for stack, d in (("pure_sh", 3.0), ("esb", 0.3), ("esi", 0.4)):
        runs.append(_run({"protocol.stack": stack, "behavior.schedule.0.controller": "A1"},
                         {"sync": {"delta_s": d, "t_b": [40.0, 41.5, None], "n_robots": 3, "concluded": 3}},
                         {"control": {"boot_jitter_s": 0.5}}))
    v = _verdict(claims.judge_stage2_pure, {"stage2": runner.Result(None, None, Path("."), runs)})
    assert v.verdict == claims.PARTLY and "1.5 s apart" in v.why and "over 0.5 s" in v.why


@pytest.mark.slow
def test_reproduce_finds_its_experiments_from_a_wheel_install(tmp_path):
    """A non-editable install: the wheel's own scenarios, claim texts and data, found from outside the checkout."""
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[1]
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w",
                    str(tmp_path / "whl"), str(root)], check=True, capture_output=True)
    (wheel,) = (tmp_path / "whl").glob("syncsbc-*.whl")
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(tmp_path / "site"),
                    str(wheel)], check=True, capture_output=True)
    probe = ("import syncsbc.experiments.claims as c, syncsbc.experiments.registry as r\n"
             "assert r.paper_dir().is_relative_to(r'{site}'), r.paper_dir()\n"
             "assert r.build_sweep(r.EXPERIMENTS['stage2'], True).specs\n"
             "print(c.judge_sbc({{}}).render().verdict)\n").format(site=tmp_path / "site")
    env = {"PYTHONPATH": str(tmp_path / "site"), "PATH": "/usr/bin:/bin"}
    out = subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() in (claims.REPRODUCED, claims.PARTLY, claims.NOT)
    listed = subprocess.run([sys.executable, "-m", "syncsbc", "reproduce", "--list"], cwd=tmp_path, env=env,
                            capture_output=True, text=True)
    assert listed.returncode == 0 and "stage2.yaml" in listed.stdout, listed.stderr


def test_group_key_holds_nested_protocol_sections():
    """stage1-tuned varies whole protocol sections, each with a mapping per component: groups still form."""
    from syncsbc.experiments.stats import group_key, label

    a = {"protocol": {"stack": "averaging", "belief": {"hyst": 1, "on": 0.42}}, "seed": 0}
    b = {"protocol": {"belief": {"on": 0.42, "hyst": 1}, "stack": "averaging"}, "seed": 1}
    assert group_key(a, ["protocol"]) == group_key(b, ["protocol"])
    assert hash(group_key(a, ["protocol"]))
    assert label(group_key(a, ["protocol"])[0]) == "averaging"


def _sync_run(stack, rules, delta, concluded, n=8, t_gt=20.0, authors_delta=None):
    sync = {"delta_s": delta, "n_robots": n, "concluded": concluded, "messages_until_convergence": {"s": 10},
            "authors": {"t_star": [], "concluded": concluded, "delta_s": authors_delta,
                        "messages_until_concluded": {"s": 4}}}
    return _run({"protocol.stack": stack, "protocol.rules": rules},
                {"t_gt_s": t_gt, "sync": sync, "messages": {"sent": 10}}, {"duration_s": 120})


def test_one_censored_delta_in_tables_and_claims():
    """A run where no robot concluded scores t_end - t_GT in the table (not dropped) and counts as censored,
    as in the claims; the authors' measure drops it."""
    runs = [_sync_run("esb", "ours", 0.5, 8, authors_delta=0.4), _sync_run("esb", "ours", None, 0),
            _sync_run("esb", "ours", 30.0, 6, authors_delta=2.0)]
    sweep = type("S", (), {"param_keys": ["protocol.stack"], "specs": runs})()
    exp = registry.EXPERIMENTS["stage2"]
    from syncsbc.experiments import report

    lines = report.markdown_table(runner.Result(exp, sweep, Path("."), runs))
    head = [c.strip() for c in lines[0].strip("|").split("|")]
    row = dict(zip(head, [c.strip() for c in lines[2].strip("|").split("|")]))
    assert row["runs"] == "3" and row["censored"] == "2/3"
    assert row["Delta (s; censored: to the end)"].startswith(f"{(0.5 + 100.0 + 30.0) / 3:.2f} ± ")
    assert row["Delta, authors' measure (s)"].startswith("1.20 ± ") and row["Delta, authors' measure (s)"].endswith("(n=2)")
    assert claims.pooled(runs, measures.delta_or_end_s).mean == pytest.approx((0.5 + 100.0 + 30.0) / 3)
    no_gt = _run({}, {"t_gt_s": None, "sync": {"n_robots": 8, "concluded": 0}}, {"duration_s": 120})
    assert math.isnan(measures.delta_or_end_s(no_gt))


def test_claims_are_judged_per_rule_set_and_compared():
    runs = []
    for rules, esb in (("ours", 0.2), ("authors", 8.0)):
        for ctrl in ("C1", "A1", "D1"):
            for stack, d in (("pure_sh", 12.0), ("esb", esb), ("esi", 0.4)):
                r = _sync_run(stack, rules, d, 8)
                r.params["behavior.schedule.0.controller"] = ctrl
                runs.append(r)
    results = {"stage2": runner.Result(registry.EXPERIMENTS["stage2"], None, Path("."), runs)}
    verdicts = claims.judge_all(results)
    bound = {rules: v for c, rules, v in verdicts if c.key == "stage2-bound"}
    assert bound["ours"].verdict == claims.REPRODUCED and bound["authors"].verdict == claims.NOT
    assert "ESB (s) 0.20 [n=1]/0.20 [n=1]/0.20 [n=1]" in bound["ours"].ours
    text = claims.compare_rules(results, verdicts)
    assert "Our rules explain the paper's numbers better" in text, text
    only = {"stage2": runner.Result(registry.EXPERIMENTS["stage2"], None, Path("."),
                                    [r for r in runs if r.params["protocol.rules"] == "ours"])}
    assert "Only our rules were run" in claims.compare_rules(only, claims.judge_all(only))


def test_report_header_warns_of_several_code_versions():
    from syncsbc.experiments import report

    assert report._version_warning(["0.1.0+gabc"]) == []
    loud = " ".join(report._version_warning(["0.1.0+gabc", "0.1.0+gdef.dirty"]))
    assert "WARNING: the runs come from 2 code versions" in loud and "uncommitted code (0.1.0+gdef.dirty)" in loud


def test_stage1_why_under_the_authors_rules_does_not_blame_normalisation():
    scen = {"protocol": {"stack": "x", "rules": "authors"}, "classifier": {"window": None}, "sensor": {"rate_hz": 22.0}}

    def run(stack, delay):
        return _run({"protocol.stack": stack}, {"t_gt_s": 10.0, "sync": {"t_gt": 10.0, "t_end": 90.0,
                                                                        "formation_delay_s": [delay]}}, scen)
    runs = [run("sample_hold", 20.0), run("averaging", 25.0), run("entropy", 5.0), run("variance", 30.0)]
    v = _verdict(claims.judge_stage1, {"stage1": runner.Result(None, None, Path("."), runs)})
    assert v.verdict == claims.NOT and "un-normalised P above 0.5" in v.why and "normalising P" not in v.why


def test_a_stage2_claim_without_runs_of_a_stack_cannot_be_scored():
    runs = [_sync_run(stack, "ours", 0.3, 8) for stack in ("pure_sh", "esb")]
    for r in runs:
        r.params["behavior.schedule.0.controller"] = "A1"
    results = {"stage2": runner.Result(registry.EXPERIMENTS["stage2"], None, Path("."), runs)}
    rows = {(c.key, rules): v for c, rules, v in claims.judge_all(results)}
    for key in ("stage2-bound", "stage2-pure", "stage2-messages", "stage2-split"):
        assert rows[key, "ours"].verdict == claims.NOT and "cannot score" in rows[key, "ours"].why, key


def test_sbc_is_reproduced_only_when_the_tcn_leads_beyond_the_error_bars(monkeypatch):
    def comparison(tcn, tcn_sd, cnn, cnn_sd, seeds=3):
        res = {a: {"accuracy": 0.80, "accuracy_sd": 0.01} for a in ("gru", "lstm", "rnn", "transformer")}
        res.update(tcn={"accuracy": tcn, "accuracy_sd": tcn_sd}, cnn={"accuracy": cnn, "accuracy_sd": cnn_sd})
        return {"results": res, "seeds_per_arch": seeds, "streams": 10}

    monkeypatch.setattr(claims, "model_card", lambda: {"test": {"accuracy": 0.98}})
    for cmp, verdict, piece in (
        (comparison(0.98, 0.002, 0.97, 0.003), claims.REPRODUCED, "sbc.reproduced"),   # 1 point > 0.5
        (comparison(0.98, 0.006, 0.975, 0.004), claims.PARTLY, "sbc.within"),          # 0.5 point < 1.0
        (comparison(0.98, 0.0, 0.97, 0.0, seeds=1), claims.PARTLY, "sbc.within"),      # one seed: no error bars
        (comparison(0.975, 0.002, 0.977, 0.003), claims.PARTLY, "sbc.tied"),            # the CNN leads, inside
        (comparison(0.97, 0.002, 0.98, 0.003), claims.PARTLY, "sbc.close"),            # the CNN leads, beyond
    ):
        monkeypatch.setattr(claims, "architectures", lambda cmp=cmp: cmp)
        finding = claims.judge_sbc({})
        assert finding.verdict == verdict and [name for name, _ in finding.why] == [piece], cmp
        v = finding.render()
        assert "{" not in v.ours + v.why
    assert "ranks 2 of six" in v.why and "cnn 0.980 ± 0.003" in v.why
