"""Every numeric scenario field has finite documented bounds; the run budget; user-protocol resolution."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from syncsbc.errors import UserError
from syncsbc.scenario import load_scenario
from syncsbc.scenario.budget import check_budget, estimate, parse_size
from syncsbc.scenario.bounds_table import BEGIN, END, markdown, render_into, rows

DOC = Path(__file__).resolve().parents[1] / "docs" / "scenarios.md"


def test_every_numeric_field_has_a_finite_lower_and_upper_bound():
    found = list(rows())
    assert len(found) > 100
    unbounded = [(where, bound) for where, _, _, bound in found if "inf" in bound]
    assert not unbounded


def test_docs_list_the_bounds_generated_from_the_schema():
    text = DOC.read_text(encoding="utf-8")
    assert BEGIN in text and END in text
    assert render_into(text) == text, "docs/scenarios.md drifted: run syncsbc.scenario.bounds_table.write_docs()"
    assert "`duration_s` | float | 120.0 | (0, 86400] |" in markdown()


@pytest.mark.parametrize(
    "override, field",
    [("duration_s=86401", "duration_s"), ("sensor.rate_hz=1001", "sensor.rate_hz"), ("physics.dt_s=1e-5", "physics.dt_s"),
     ("robots.placement={kind: explicit, poses: [{x_m: 0.5, y_m: 0.5, theta_rad: 1e6}]}", "robots.placement.poses.0.theta_rad")],
)
def test_values_outside_their_bound_name_the_field(override, field):
    extra = ["robots.count=1"] if "poses" in override else []
    with pytest.raises(UserError, match=field.replace(".", r"\.")):
        load_scenario(None, [override, *extra])


def test_defaults_sit_inside_every_bound():
    load_scenario(None)
    for example in sorted((DOC.parents[1] / "scenarios" / "examples").glob("*.yaml")):
        load_scenario(example)


def test_estimate_grows_with_the_run_and_the_budget_refuses_naming_the_field():
    small, large = load_scenario(None), load_scenario(None, ["duration_s=1200"])
    assert estimate(large).events == pytest.approx(10 * estimate(small).events)
    assert estimate(large).memory_bytes > estimate(small).memory_bytes
    with pytest.raises(UserError, match="output.robots_rate_hz|sensor.rate_hz|network.radius_m|protocol.step_s"):
        check_budget(load_scenario(None, ["duration_s=86400", "robots.count=100", "robots.placement={kind: random}",
                                          "arena.scale_with_robots=true"]), "x.yaml", max_memory_bytes=parse_size("600MiB"))
    assert math.isclose(parse_size("2GiB"), 2 * 2**30) and parse_size("500MB") == 500e6


MAJORITY = """
import numpy as np
from syncsbc.protocols.base import Protocol, ProtocolView


class Majority(Protocol):
    def __init__(self, robot_id, n_classes, quorum: int = 2):
        super().__init__(robot_id, n_classes)
        self.quorum = quorum

    def on_prediction(self, now, p):
        return []

    def view(self):
        z = np.zeros(self.n_classes)
        return ProtocolView(z, z, z, z)
"""


def test_a_module_next_to_the_scenario_resolves_from_another_directory(tmp_path, monkeypatch):
    folder = tmp_path / "exp"
    folder.mkdir()
    (folder / "majority_next_to_it.py").write_text(MAJORITY)
    (folder / "sc.yaml").write_text("protocol: {stack: majority_next_to_it:Majority, params: {quorum: 3}}\n")
    monkeypatch.chdir(tmp_path)
    assert load_scenario(folder / "sc.yaml").protocol.stack == "majority_next_to_it:Majority"
    with pytest.raises(UserError, match=r"protocol\.params\.quorum: expected int"):
        load_scenario(folder / "sc.yaml", ["protocol.params.quorum=many"])


def test_an_installed_entry_point_names_a_protocol(tmp_path, monkeypatch):
    (tmp_path / "majority_by_entry_point.py").write_text(MAJORITY)
    info = tmp_path / "majority_plugin-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: majority-plugin\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[syncsbc.protocols]\nmajority = majority_by_entry_point:Majority\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    sc = load_scenario(None, ["protocol.stack=majority"])
    assert sc.protocol.stack == "majority_by_entry_point:Majority"


def test_scenario_bounds_command_prints_the_docs_table():
    from typer.testing import CliRunner

    from syncsbc.cli import app

    out = CliRunner().invoke(app, ["scenario", "bounds"])
    assert out.exit_code == 0, out.output
    assert out.output == markdown()
    assert "| `protocol.belief.on` (averaging) | float | 0.6 |" in out.output
