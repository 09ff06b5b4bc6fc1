"""Bands fitted for 100 and 1000 robots (shipped as builtin:robots-100 / builtin:robots-1000) and the sweeps that use them.

The 8-robot builtin bands never see a 100-robot dispersal converge: in the scaled arena about 40% of the
robots never reach a wall, so scatter levels off near 0.43 (band: >= 0.498) and radial variance near
0.05 (band: <= 0.0245). The fitted bands find t_GT there (docs/metrics.md "Bands for 100 and 1000 robots").
"""

import pytest

import syncsbc
from syncsbc.experiments.sweep import load_sweep
from syncsbc.measure.bands import load_bands
from syncsbc.scenario.load import load_scenario

@pytest.mark.parametrize("n", [100, 1000])
def test_scale_bands_load_and_band_dispersal(n):
    bands = load_bands(f"builtin:robots-{n}")
    assert "dispersal" in bands.behaviors
    d = bands["dispersal"]
    assert set(d.bands) == {"scatter", "radial_variance"} and d.hold_s == 5.0
    # Both sit below the 8-robot dispersal band (scatter >= 0.4978): large swarms never line the walls.
    assert d.bands["scatter"].lo < load_bands("builtin")["dispersal"].bands["scatter"].lo
    assert bands.fit["method"] == "annotations"


def test_bands_1000_only_fit_dispersal():
    # Fitted with --base none: a behavior without 1000-robot runs gets no bands (and no t_GT), not 8-robot ones.
    assert set(load_bands("builtin:robots-1000").behaviors) == {"dispersal"}


def _d1_100(bands: str):
    # Seed 1 of the calibration runs: t_GT 70.7 s under the 100-robot bands. Physics only, ~2 s of wall time.
    return load_scenario("scenarios/examples/dispersal-d1.yaml", seed=1, overrides=[
        "robots.count=100", "arena.scale_with_robots=true", "robots.placement={kind: random}",
        "duration_s=80", "output.tof_stream=false", f"metrics.bands={bands}",
    ])


def test_100_robot_dispersal_converges_under_its_bands_not_the_builtin():
    fitted = syncsbc.simulate(_d1_100("builtin:robots-100")).summary
    assert fitted.t_gt_s == pytest.approx(70.7, abs=1.0)
    builtin = syncsbc.simulate(_d1_100("builtin")).summary
    assert builtin.t_gt_s is None


@pytest.mark.parametrize("name,n", [("beyond-100", 100), ("beyond-1000", 1000)])
def test_scale_sweeps_validate_and_point_at_their_bands(name, n):
    sweep = load_sweep(f"scenarios/paper/{name}.yaml")
    assert len(sweep.specs) == 4  # ESB and ESI under both rule sets
    assert {spec.params["protocol.rules"] for spec in sweep.specs} == {"ours", "authors"}
    for spec in sweep.specs:
        assert spec.scenario["robots"]["count"] == n
        bands = spec.scenario["metrics"]["bands"]
        assert bands == f"builtin:robots-{n}"
