"""Scenario loading: defaults, overrides, includes, schema, resolved dumps."""

from __future__ import annotations

import json

import pytest
import yaml

from syncsbc.cli import main
from syncsbc.errors import UserError
from syncsbc.scenario import Scenario, dump_scenario, load_scenario, parse_override, scenario_from_dict


def test_defaults_are_the_papers_setup():
    sc = load_scenario(None)
    assert sc.robots.count == 8
    assert (sc.arena.width_m, sc.arena.height_m) == (1.71, 1.42)
    assert sc.physics.dt_s == 0.02 and sc.control.rate_hz == 20 and sc.sensor.rate_hz == 22
    assert sc.behavior.detection.effective_m == pytest.approx(1.2)


def test_every_example_validates():
    from pathlib import Path

    files = sorted(Path("scenarios/examples").glob("*.yaml"))
    assert len(files) >= 9
    for f in files:
        load_scenario(f)


def test_override_types_and_paths():
    sc = load_scenario(
        "scenarios/examples/aggregation-a1.yaml",
        overrides=["robots.count=5", "sensor.fov_deg=30.5", "behavior.schedule.0.controller=D2", "output.tof_stream=false"],
    )
    assert sc.robots.count == 5
    assert sc.sensor.fov_deg == 30.5
    assert sc.behavior.schedule[0].controller == "D2"
    assert sc.output.tof_stream is False


def test_seed_argument_wins():
    assert load_scenario(None, overrides=["seed=3"], seed=9).seed == 9


def test_parse_override_rejects_garbage():
    with pytest.raises(UserError):
        parse_override("no-equals-sign")
    with pytest.raises(UserError):
        parse_override("=3")


def test_override_list_index_out_of_range():
    with pytest.raises(UserError, match="out of range"):
        load_scenario("scenarios/examples/aggregation-a1.yaml", overrides=["behavior.schedule.3.controller=A1"])


def test_include_merges_and_file_wins(tmp_path):
    (tmp_path / "base.yaml").write_text("duration_s: 30\nrobots: {count: 4}\nsensor: {rays: 3}\n")
    (tmp_path / "top.yaml").write_text("include: base.yaml\nrobots: {count: 6}\n")
    sc = load_scenario(tmp_path / "top.yaml")
    assert (sc.duration_s, sc.robots.count, sc.sensor.rays) == (30, 6, 3)


def test_dump_round_trips():
    sc = load_scenario("scenarios/examples/cyclic-pursuit-c2.yaml", overrides=["robots.actuation_noise.linear_std_mps=0.01"])
    again = scenario_from_dict(yaml.safe_load(dump_scenario(sc)))
    assert again == sc


def test_inline_controller():
    sc = scenario_from_dict(
        {"behavior": {"schedule": [{"controller": {"v_f_mps": 0.05, "omega_f_radps": 1, "v_t_mps": 0.05, "omega_t_radps": -1}}]}}
    )
    assert sc.behavior.schedule[0].controller.omega_t_radps == -1


def test_area_scaling_keeps_density():
    sc = scenario_from_dict({"robots": {"count": 32, "placement": {"kind": "random"}}, "arena": {"scale_with_robots": True}})
    w, h = sc.arena.size_for(32)
    assert w * h / 32 == pytest.approx(1.71 * 1.42 / 8)


def test_schema_command_prints_json_schema(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["scenario", "schema"])
    assert exc.value.code == 0
    schema = json.loads(capsys.readouterr().out)
    assert schema["title"] == "Scenario"
    assert "robots" in schema["properties"]
    assert schema["additionalProperties"] is False


def test_show_command_resolves(capsys):
    with pytest.raises(SystemExit):
        main(["scenario", "show", "scenarios/examples/dispersal-d3.yaml", "--set", "duration_s=7"])
    data = yaml.safe_load(capsys.readouterr().out)
    assert data["duration_s"] == 7 and data["behavior"]["schedule"][0]["controller"] == "D3"
    assert Scenario.model_validate(data)
