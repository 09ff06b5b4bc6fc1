"""Bad network and fault settings: one clear line naming the file and field, exit code 2, no traceback."""

from __future__ import annotations

import pytest

from syncsbc.cli import main
from syncsbc.scenario import scenario_from_dict

CASES = {
    "loss-above-one": ("network: {loss: {model: bernoulli, p: 1.5}}", "network.loss.p: Input should be less than or equal to 1"),
    "negative-loss": ("network: {loss: {p: -0.1}}", "network.loss.p: Input should be greater than or equal to 0"),
    "ge-probability": ("network: {loss: {model: gilbert_elliott, loss_bad: 2}}", "network.loss.loss_bad"),
    "duplicate-p": ("network: {duplicate_p: 1.01}", "network.duplicate_p"),
    "negative-latency": ("network: {latency: {delay_s: -0.01}}", "network.latency.delay_s: Input should be greater than or equal to 0"),
    "negative-min": ("network: {latency: {model: exponential, min_s: -1}}", "network.latency.min_s"),
    "mean-below-min": ("network: {latency: {model: exponential, min_s: 0.1, mean_s: 0.05}}", "network.latency: mean_s (0.05) must exceed min_s (0.1)"),
    "uniform-reversed": ("network: {latency: {model: uniform, low_s: 0.2, high_s: 0.1}}", "network.latency: high_s (0.1) must be at least low_s (0.2)"),
    "unknown-latency": ("network: {latency: {model: gamma}}", "network.latency: unknown latency model; expected one of constant, uniform"),
    "unknown-loss": ("network: {loss: {model: rayleigh}}", "network.loss: unknown loss model"),
    "per-link-has-no-per": ("network: {latency: {model: per_link, per: copy}}", "network.latency.per: unknown key"),
    "zero-radius": ("network: {radius_m: 0}", "network.radius_m: Input should be greater than 0"),
    "bad-range-check": ("network: {range_check: sometimes}", "network.range_check"),
    "queue-without-bitrate": ("network: {capacity: {queue_limit: 3}}", "network.capacity: queue_limit needs bitrate_bps"),
    "collisions-without-bitrate": ("network: {capacity: {collisions: true}}", "network.capacity: collisions needs bitrate_bps"),
    "range-for-missing-robot": ("network: {ranges: [{robots: [8], radius_m: 0.5}]}", "network.ranges.0.robots: robot(s) [8] do not exist (count is 8)"),
    "range-twice": ("network: {ranges: [{robots: [1]}, {robots: [1]}]}", "network.ranges.1.robots: robot 1 already has a radius in network.ranges.0"),
    "partition-missing-robot": ("faults: {partitions: [{groups: [[0, 1], [2, 9]]}]}", "faults.partitions.0.groups.1: robot(s) [9] do not exist (count is 8)"),
    "partition-robot-twice": ("faults: {partitions: [{groups: [[0, 1], [1, 2]]}]}", "faults.partitions.0: robot 1 is in group 0 and in group 1"),
    "partition-empty-group": ("faults: {partitions: [{groups: [[0], []]}]}", "faults.partitions.0: group 1 is empty"),
    "partition-cuts-nothing": ("faults: {partitions: [{groups: [[0, 1, 2, 3, 4, 5, 6, 7]]}]}", "faults.partitions.0.groups: one group holds every robot"),
    "partition-negative-start": ("faults: {partitions: [{groups: [[0]], start_s: -1}]}", "faults.partitions.0.start_s"),
    "partition-zero-duration": ("faults: {partitions: [{groups: [[0]], duration_s: 0}]}", "faults.partitions.0.duration_s"),
    "blackout-missing-robot": ("faults: {blackouts: [{robots: [-1]}]}", "faults.blackouts.0.robots: robot(s) [-1] do not exist"),
    "isolate-missing-robot": ("faults: {isolate: [{robot: 12}]}", "faults.isolate.0.robot: robot(s) [12] do not exist"),
    "isolate-bad-choice": ("faults: {isolate: [{robot: somebody}]}", "faults.isolate.0.robot: expected a robot index (0-based) or 'random'"),
    "crash-overlap": (
        "faults: {crashes: [{robot: 3, at_s: 10, restart_after_s: 20}, {robot: 3, at_s: 25}]}",
        "faults.crashes.1: robot 3 is already down 10-30 s (faults.crashes.0); crash windows of one robot must not overlap",
    ),
    "crash-forever-overlap": (
        "faults: {crashes: [{robot: 2, at_s: 5}, {robot: 2, at_s: 50, restart_after_s: 1}]}",
        "faults.crashes.1: robot 2 is already down 5 s on",
    ),
    "random-crash-no-robot-left": (
        "robots: {count: 2}\nfaults: {crashes: [{robot: 0, at_s: 1}, {robot: 1, at_s: 1}, {robot: random, at_s: 2}]}",
        "faults.crashes.2.robot: no robot is free",
    ),
    "clock-twice": (
        "faults: {clocks: {robots: [{robot: 1, offset_s: 0.1}, {robot: 1, drift_ppm: 3}]}}",
        "faults.clocks.robots.1: robot 1 already has a clock (faults.clocks.robots.0)",
    ),
    "drift-too-large": ("faults: {clocks: {robots: [{robot: 0, drift_ppm: 2e6}]}}", "faults.clocks.robots.0.drift_ppm"),
    "unknown-fault-key": ("faults: {meteors: []}", "faults.meteors: unknown key"),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_setting_one_line_exit_2(name, tmp_path, capsys):
    text, expected = CASES[name]
    path = tmp_path / f"{name}.yaml"
    path.write_text(text + "\n")
    with pytest.raises(SystemExit) as exc:
        main(["scenario", "validate", str(path)])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert "Traceback" not in err
    line = " ".join(err.split())  # rich may wrap long lines when the terminal is narrow
    assert path.name in line
    assert expected in line, line


def test_good_settings_validate_and_round_trip():
    data = {
        "network": {
            "radius_m": 0.6,
            "ranges": [{"robots": [0, 1], "radius_m": 1.0}],
            "range_check": "both",
            "latency": {"model": "lognormal", "min_s": 0.002, "mean_s": 0.04, "sigma": 0.7, "per": "copy"},
            "loss": {"model": "gilbert_elliott"},
            "capacity": {"bitrate_bps": 250000, "queue_limit": 4, "collisions": True},
        },
        "faults": {
            "partitions": [{"groups": [[0, 1], [2, 3]], "direction": "one_way", "start_s": 10, "duration_s": 5}],
            "blackouts": [{"robots": [4], "start_s": 1}],
            "isolate": [{"robot": "random", "start_s": 3, "duration_s": 2}],
            "crashes": [{"robot": 5, "at_s": 2, "restart_after_s": 3, "keep_state": True}, {"robot": 5, "at_s": 5}],
            "clocks": {"offset_std_s": 0.01, "robots": [{"robot": 7, "drift_ppm": -40}]},
        },
    }
    sc = scenario_from_dict(data)
    assert sc.network.radii_m(8)[:3] == [1.0, 1.0, 0.6]
    assert scenario_from_dict(sc.model_dump(mode="json")) == sc
