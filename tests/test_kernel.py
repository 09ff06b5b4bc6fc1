"""The kernel: run directories, determinism, timing of reads and controls, the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

import syncsbc
from syncsbc.cli import main
from syncsbc.sim.kernel import Kernel
from syncsbc.sim.result import METRICS_COLUMNS, ROBOTS_COLUMNS

SHORT = ["duration_s=6", "robots.count=4"]


def _scenario(*extra, seed=0):
    return syncsbc.load_scenario("scenarios/examples/cyclic-pursuit-c1.yaml", overrides=[*SHORT, *extra], seed=seed)


def test_run_directory_files_and_summary(tmp_path):
    result = syncsbc.simulate(_scenario())
    out = result.write(tmp_path / "run")
    for name in ("scenario.yaml", "summary.json", "metrics.csv", "robots.csv", "tof.npz"):
        assert (out / name).is_file(), name
    summary = json.loads((out / "summary.json").read_text())
    for key in ("seed", "robots", "duration_s", "wall_time_s", "real_time_factor", "t_gt_s", "segments"):
        assert key in summary
    assert summary["robots"] == 4 and summary["duration_s"] == 6
    assert summary["real_time_factor"] > 0
    header = (out / "metrics.csv").read_text().splitlines()[0]
    assert header == ",".join(METRICS_COLUMNS)
    rows = (out / "robots.csv").read_text().splitlines()
    assert rows[0] == ",".join(ROBOTS_COLUMNS)
    # 10 Hz rows for 4 robots over 6 s, both ends included
    assert len(rows) - 1 == 4 * 61
    again = syncsbc.load_scenario(out / "scenario.yaml")
    assert again == result.scenario


def test_same_seed_same_bytes_other_seed_differs(tmp_path):
    a = syncsbc.simulate(_scenario(seed=5)).write(tmp_path / "a")
    b = syncsbc.simulate(_scenario(seed=5)).write(tmp_path / "b")
    c = syncsbc.simulate(_scenario(seed=6)).write(tmp_path / "c")
    assert (a / "robots.csv").read_bytes() == (b / "robots.csv").read_bytes()
    assert (a / "metrics.csv").read_bytes() == (b / "metrics.csv").read_bytes()
    assert (a / "robots.csv").read_bytes() != (c / "robots.csv").read_bytes()


def test_sensor_stream_rate_and_phases():
    sim = Kernel(_scenario("sensor.rate_hz=22"))
    result = sim.run()
    firsts = []
    for t, d in result.tof:
        gaps = np.diff(t)
        assert np.allclose(gaps, 1 / 22), "each robot samples at exactly its own 22 Hz clock"
        assert len(t) in (132, 133)
        assert np.all((d >= 0) & (d <= sim.scenario.sensor.range_m))
        firsts.append(t[0])
    assert len(set(np.round(firsts, 9))) == 4, "robots have independent sensor phases"
    assert all(0 <= f < 1 / 22 for f in firsts)


def test_commands_take_effect_after_the_control_update():
    # One robot driving straight (nothing to detect): it starts moving only after its first control
    # update, and only from the tick after it.
    sc = syncsbc.load_scenario(
        None,
        overrides=[
            "duration_s=1", "robots.count=1", "output.robots_rate_hz=50", "protocol.stack=none",
            "robots.placement={kind: explicit, poses: [{x_m: 0.3, y_m: 0.71, theta_rad: 0.0}]}",
            "behavior.schedule=[{controller: {v_f_mps: 0.1, omega_f_radps: 0.0, v_t_mps: 0.1, omega_t_radps: 0.0}}]",
        ],
    )
    sim = Kernel(sc)
    first_control = float(sim.next_control_s[0])
    result = sim.run()
    t, x = result.robots[:, 0], result.robots[:, 2]
    dt = sc.physics.dt_s
    tick_after = np.ceil(first_control / dt + 1e-9) * dt
    assert np.allclose(x[t <= tick_after + 1e-9], 0.3, atol=1e-9)
    assert x[-1] == pytest.approx(0.3 + 0.1 * (1.0 - tick_after), abs=0.01)


def test_progress_callback_reaches_the_end():
    seen = []
    syncsbc.simulate(_scenario(), progress=lambda now, total: seen.append((now, total)))
    assert seen[-1] == (6.0, 6.0)
    assert all(a[0] <= b[0] for a, b in zip(seen, seen[1:]))


def test_timed_switch_starts_a_new_segment():
    sc = _scenario("duration_s=8", "behavior.schedule=[{controller: C1, until: {time_s: 4}}, {controller: D1}]")
    result = syncsbc.simulate(sc)
    segs = result.summary.segments
    assert [s.controller for s in segs] == ["C1", "D1"]
    assert segs[1].start_s == pytest.approx(4.0)
    assert segs[0].end_s == pytest.approx(4.0)


def test_halted_override_never_moves():
    result = syncsbc.simulate(_scenario("behavior.overrides=[{robots: [2], halted: true}]"))
    mine = result.robots[result.robots[:, 1] == 2]
    assert np.all(mine[:, 5] == 0) and np.all(mine[:, 6] == 0), "it never drives"
    # others may push it a little (contacts are physical), but it goes nowhere by itself
    assert np.ptp(mine[:, 2]) < 0.02 and np.ptp(mine[:, 3]) < 0.02


def test_cli_run_json(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["run", "scenarios/examples/dispersal-d1.yaml", "--out", str(tmp_path / "r"), "--json",
              "--set", "duration_s=3", "--seed", "4"])
    assert exc.value.code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["seed"] == 4 and summary["controller"] == "D1"
    assert (tmp_path / "r" / "robots.csv").is_file()


def test_cli_run_table(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["run", "scenarios/examples/aggregation-a1.yaml", "--out", str(tmp_path / "r"), "-q", "--set", "duration_s=2"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "real-time factor" in out and "aggregation" in out


def test_fast_tick_path_equals_general_path():
    sc = _scenario("duration_s=10")
    fast = Kernel(sc)
    assert fast._one_event_per_tick
    slow = Kernel(sc)
    slow._one_event_per_tick = False
    assert np.array_equal(fast.run().robots, slow.run().robots)


def test_sensor_faster_than_physics_keeps_every_sample():
    sim = Kernel(_scenario("sensor.rate_hz=80", "control.rate_hz=60"))
    assert not sim._one_event_per_tick
    result = sim.run()
    for t, _ in result.tof:
        assert len(t) in (480, 481)
        assert np.allclose(np.diff(t), 1 / 80)


def test_cli_passes_a_commands_exit_code_through(monkeypatch):
    import typer

    from syncsbc import cli

    @cli.app.command("exit-three", hidden=True)
    def _exit_three() -> None:
        raise typer.Exit(3)

    with pytest.raises(SystemExit) as exc:
        main(["exit-three"])
    assert exc.value.code == 3


def test_unknown_command_is_a_usage_error_not_a_traceback(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["nosuchcmd"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "No such command" in err and "Traceback" not in err
