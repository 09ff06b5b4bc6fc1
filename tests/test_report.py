"""Reading run directories back, the metrics PNG and the GIF, on synthetic run directories."""

import json

import numpy as np
import pytest
import yaml
from PIL import Image

from syncsbc.errors import UserError
from syncsbc.measure.bands import load_bands
from syncsbc.measure.convergence import converged_mask, detect_convergence
from syncsbc.measure.metrics import METRIC_NAMES, swarm_metrics_series
from syncsbc.report.plot import belief_classes, plot_run, save_figure
from syncsbc.report.render import frame_indices, render_gif
from syncsbc.report.rundir import RunDir, read_csv

W, H = 1.71, 1.42


def ring_track(n: int, duration_s: float, rate_hz: float):
    """n robots turning counter-clockwise at 0.06 m/s about a ring of 0.35 m; until t = 4 s they alternate
    0.2 m inside and outside it (radial variance 0.032, outside the builtin cyclic-pursuit band)."""
    t = np.arange(0, duration_s + 1e-9, 1 / rate_hz)
    spread = np.where(t < 4.0 - 1e-9, 0.2, 0.0)[:, None] * (-1.0) ** np.arange(n)[None, :]
    radius = 0.35 + spread
    phase = np.linspace(0, 2 * np.pi, n, endpoint=False)[None, :] + 0.06 / 0.35 * t[:, None]
    pos = np.stack([0.85 + radius * np.cos(phase), 0.71 + radius * np.sin(phase)], axis=-1)
    vel = np.gradient(pos, t, axis=0)
    theta = np.arctan2(vel[..., 1], vel[..., 0])
    return t, pos, vel, theta


def write_run(path, n=5, duration_s=12.0, rate_hz=5.0, messages=False, beliefs=None, robots_rows=True):
    """A run directory like the kernel's, for a cyclic-pursuit ring (metrics computed from the track)."""
    path.mkdir(parents=True, exist_ok=True)
    t, pos, vel, theta = ring_track(n, duration_s, rate_hz)
    m = swarm_metrics_series(pos, vel, W, H)
    bands = load_bands("builtin")
    t_gt = detect_convergence(t, m, bands, "cyclic_pursuit")
    conv = converged_mask(t, t_gt)
    with open(path / "metrics.csv", "w") as fh:
        fh.write(",".join(["time_s", *METRIC_NAMES, "converged"]) + "\n")
        for k in range(len(t)):
            fh.write(",".join([f"{t[k]:.4f}", *(f"{m[name][k]:.6g}" for name in METRIC_NAMES), str(conv[k])]) + "\n")
    if robots_rows:
        with open(path / "robots.csv", "w") as fh:
            fh.write("time_s,robot,x_m,y_m,theta_rad,v_mps,omega_radps,tof_m,detected\n")
            for k in range(len(t)):
                for i in range(n):
                    tof = 0.3 if i == 0 else 1.5
                    fh.write(f"{t[k]:.4f},{i},{pos[k, i, 0]:.5f},{pos[k, i, 1]:.5f},{theta[k, i]:.5f},0.06,0.17,{tof},{int(i == 0)}\n")
    summary = {
        "seed": 3, "robots": n, "duration_s": duration_s, "wall_time_s": 0.1, "real_time_factor": duration_s / 0.1,
        "t_gt_s": t_gt, "behavior": "cyclic_pursuit", "arena_w_m": W, "arena_h_m": H,
        "segments": [{"behavior": "cyclic_pursuit", "controller": "C1", "start_s": 0.0, "end_s": duration_s, "t_gt_s": t_gt}],
    }
    (path / "summary.json").write_text(json.dumps(summary))
    (path / "scenario.yaml").write_text(yaml.safe_dump({"robots": {"count": n, "radius_m": 0.058}, "metrics": {"bands": "builtin"}}))
    if messages:
        with open(path / "messages.csv", "w") as fh:
            # The message journal's layout (syncsbc.net.journal): time column t_s, rows in event order.
            fh.write("t_s,event,msg_id,kind,sender,receiver,bytes,latency_s,reason,duplicate\n")
            for k, tk in enumerate(t[::2]):
                fh.write(f"{float(tk)!r},send,{k},belief,{k % n},,12,,,0\n")
                fh.write(f"{float(tk) + 0.01!r},deliver,{k},belief,{k % n},{(k + 1) % n},12,0.01,,0\n")
                fh.write(f"{float(tk) + 0.01!r},drop,{k},belief,{k % n},{(k + 2) % n},12,,loss,0\n")
    if beliefs is not None:
        with open(path / "beliefs.csv", "w") as fh:
            if beliefs == "semicolon":
                fh.write("time_s,robot,P,I,b,s,anomaly\n")
            else:
                fh.write("time_s,robot,P_aggregation,P_cyclic_pursuit,P_dispersal,I_0,I_1,I_2,b_0,b_1,b_2,s,anomaly\n")
            for tk in t[::5]:
                for i in range(n):
                    p = [0.1, 0.8, 0.1] if tk > 3 else [0.4, 0.3, 0.3]
                    b = [0, int(tk > 6), 0]
                    cells = [";".join(map(str, p)), ";".join(map(str, p)), ";".join(map(str, b))] if beliefs == "semicolon" else [*map(str, p), *map(str, p), *map(str, b)]
                    fh.write(",".join([f"{tk:.4f}", str(i), *cells, "0", "0.1"]) + "\n")
    return path


@pytest.fixture
def run_dir(tmp_path):
    return write_run(tmp_path / "ring")


# ---------------------------------------------------------------- reading back


def test_rundir_reads_tables(run_dir):
    run = RunDir(run_dir)
    t, pos, _, _ = ring_track(5, 12.0, 5.0)
    assert run.arena_m == (W, H) and run.robot_radius_m == 0.058 and run.duration_s == 12.0
    np.testing.assert_allclose(run.metrics["time_s"], t, atol=1e-4)
    assert set(METRIC_NAMES) <= set(run.metrics)
    tr = run.robots
    assert tr["x_m"].shape == (len(t), 5)
    np.testing.assert_allclose(tr["x_m"], pos[..., 0], atol=1e-5)
    np.testing.assert_array_equal(tr.robots, np.arange(5))
    assert tr.index_at(0.45) == 2 and tr.index_at(-1) == 0
    assert run.messages is None and run.beliefs is None
    assert run.segment_at(5.0)["controller"] == "C1"
    # The ring is in the builtin cyclic-pursuit bands once it is round (t = 4 s) and stays there.
    assert run.summary.t_gt_s == pytest.approx(4.0)


def test_rundir_messages_and_vector_beliefs(tmp_path):
    for style in ("columns", "semicolon"):
        run = RunDir(write_run(tmp_path / style, messages=True, beliefs=style))
        msgs = run.messages
        assert set(msgs["event"]) == {"send", "deliver", "drop"}
        assert np.all(np.diff(msgs["time_s"]) >= 0) and set(msgs["reason"]) == {"", "loss"}
        assert np.isnan(msgs["receiver"][msgs["event"] == "send"]).all()
        assert np.isfinite(msgs["latency_s"][msgs["event"] == "deliver"]).all()
        b = run.beliefs
        assert b["P"].shape == (len(b.time_s), 5, 3) and b["b"].shape == b["P"].shape
        np.testing.assert_allclose(b["P"][-1, 0], [0.1, 0.8, 0.1])
        classes = belief_classes(b)
        assert classes[0, 0] == -1 and classes[-1, 0] == 1  # committed to cyclic pursuit late on


def test_messages_time_column_names(run_dir):
    (run_dir / "messages.csv").write_text("time_s,event,sender,receiver\n0.5,deliver,0,1\n0.2,send,1,\n")
    msgs = RunDir(run_dir).messages
    np.testing.assert_array_equal(msgs["time_s"], [0.2, 0.5])  # sorted by time
    assert list(msgs["event"]) == ["send", "deliver"]
    (run_dir / "messages.csv").write_text("when,event\n0.5,deliver\n")
    with pytest.raises(UserError, match="time_s"):
        RunDir(run_dir).messages
    (run_dir / "messages.csv").write_text("t_s,event\nsoon,deliver\n")
    with pytest.raises(UserError, match="line 2, column time_s"):
        RunDir(run_dir).messages


def test_missing_and_bad_run_dirs(tmp_path, run_dir):
    with pytest.raises(UserError, match="not found"):
        RunDir(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(UserError, match="summary.json"):
        RunDir(tmp_path / "empty")
    (run_dir / "robots.csv").unlink()
    run = RunDir(run_dir)
    with pytest.raises(UserError, match="robots.csv"):
        run.robots
    with pytest.raises(UserError, match="robots.csv"):
        render_gif(run_dir, tmp_path / "x.gif")


@pytest.mark.parametrize(
    "text, needle",
    [
        ("time_s,scatter\n0,1\n", "missing column"),
        ("", "empty file"),
        ("time_s,scatter,radial_variance,average_speed,angular_momentum,group_rotation\n0,1,2,3,4,x\n", "line 2, column group_rotation"),
        ("time_s,scatter,radial_variance,average_speed,angular_momentum,group_rotation\n0,1,2,3,4\n", "line 2: 5 fields"),
        ("time_s,scatter,radial_variance,average_speed,angular_momentum,group_rotation\n1,1,2,3,4,5\n0,1,2,3,4,5\n", "backwards"),
    ],
)
def test_bad_metrics_csv(run_dir, text, needle):
    (run_dir / "metrics.csv").write_text(text)
    with pytest.raises(UserError) as err:
        RunDir(run_dir).metrics
    assert needle in str(err.value) and "metrics.csv" in str(err.value)


def test_read_csv_fast_and_slow_paths_agree(tmp_path):
    p = tmp_path / "a.csv"
    p.write_text("a,b\n1,2\n3,4\n")
    fast = read_csv(p, required=("a",))
    p.write_text("a,b\n1,2\n3,\n")  # a gap forces the csv-module path
    slow = read_csv(p, required=("a",))
    np.testing.assert_array_equal(fast["a"], slow["a"])
    assert np.isnan(slow["b"][1])
    p.write_text("a,b\n")
    assert read_csv(p)["a"].shape == (0,)


# ---------------------------------------------------------------- figures


def test_plot_returns_a_figure(tmp_path, run_dir):
    import matplotlib.figure

    fig = plot_run(run_dir)
    assert isinstance(fig, matplotlib.figure.Figure)
    assert len(fig.axes) == len(METRIC_NAMES)
    assert fig.axes[-1].get_xlabel() == "time (s)"
    base_h = fig.get_figheight()
    out = save_figure(fig, tmp_path / "m.png")
    with Image.open(out) as im:
        assert im.format == "PNG"
    rich = write_run(tmp_path / "rich", messages=True, beliefs="columns")
    fig = plot_run(rich)
    assert fig.get_figheight() > base_h  # message and belief panels were added
    labels = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    assert "no belief yet" in labels  # every colour of the belief lanes is in a legend
    b_axis = next(ax for ax in fig.axes if ax.get_ylabel() == "b per robot")
    ticks = [t.get_text() for t in b_axis.get_yticklabels() if t.get_text()]
    assert ticks and all(t.isdigit() for t in ticks)  # robot ids, not 0.0, 2.5, ...
    fig = plot_run(rich, panels="scatter,s")
    assert [ax.get_ylabel() for ax in fig.axes] == ["scatter", "s per robot"]
    with pytest.raises(UserError, match="unknown panel"):
        plot_run(rich, panels="scatter,nope")
    for suffix in (".svg", ".pdf"):
        assert save_figure(plot_run(run_dir, panels="scatter"), tmp_path / f"m{suffix}").stat().st_size > 1000


def test_frame_indices():
    np.testing.assert_array_equal(frame_indices(10, 1, 100), np.arange(10))
    np.testing.assert_array_equal(frame_indices(10, 3, 100), [0, 3, 6, 9])
    assert len(frame_indices(1000, 1, 7)) <= 7
    assert len(frame_indices(0, 1, 7)) == 0
    with pytest.raises(UserError):
        frame_indices(10, 0, 5)


def test_render_gif(tmp_path):
    run_dir = write_run(tmp_path / "ring", messages=True)
    out = render_gif(run_dir, tmp_path / "r.gif", max_frames=4, fps=5)
    with Image.open(out) as im:
        assert im.format == "GIF" and im.n_frames == 4
        frame = np.asarray(im.convert("RGB"))
    red = (frame[..., 0] > 180) & (frame[..., 1] < 80) & (frame[..., 2] < 80)
    assert red.sum() > 10  # robot 0's ray is detecting


def test_cli_plot_render_and_errors(tmp_path, run_dir, capsys):
    from syncsbc.cli import main

    for argv in (["plot", str(run_dir)], ["render", str(run_dir), "--max-frames", "2", "--out", str(tmp_path / "c.gif")]):
        with pytest.raises(SystemExit) as ex:
            main(argv)
        assert ex.value.code == 0
    assert (run_dir / "metrics.png").is_file() and (tmp_path / "c.gif").is_file()
    capsys.readouterr()
    with pytest.raises(SystemExit) as ex:
        main(["plot", str(tmp_path / "missing")])
    assert ex.value.code == 2
    err = capsys.readouterr().err.strip()
    assert "run directory not found" in err and len(err.splitlines()) == 1


def test_forward_fill_holds_each_robots_last_value():
    import numpy as np

    from syncsbc.report.plot import forward_fill

    nan = np.nan
    x = np.array([[nan, 1.0], [2.0, nan], [nan, nan], [3.0, 4.0]])
    got = forward_fill(x)
    np.testing.assert_array_equal(np.isnan(got[0]), [True, False])
    np.testing.assert_array_equal(got[1:], [[2.0, 1.0], [2.0, 1.0], [3.0, 4.0]])
    v = forward_fill(np.array([[[nan, nan]], [[0.2, 0.8]], [[nan, nan]]]))
    np.testing.assert_array_equal(v[2, 0], [0.2, 0.8])


def test_plot_shows_partition_sync_instants_and_delta(tmp_path):
    """A partition run's figure: the window shaded and labelled on every panel, s beside b, t* marked, Δ written."""
    run_dir = write_run(tmp_path / "part", messages=True, beliefs="columns")
    # s follows b 1 s later; the scenario partitions robots 0-1 from the rest from 2 s to 5 s
    rows = (run_dir / "beliefs.csv").read_text().splitlines()
    header = rows[0].replace(",s,", ",s_0,s_1,s_2,")
    body = []
    for line in rows[1:]:
        c = line.split(",")
        c[11:12] = ["0", str(int(float(c[0]) > 7)), "0"]
        body.append(",".join(c))
    (run_dir / "beliefs.csv").write_text("\n".join([header, *body]) + "\n")
    scenario = yaml.safe_load((run_dir / "scenario.yaml").read_text())
    scenario["faults"] = {"partitions": [{"groups": [[0, 1]], "direction": "symmetric", "start_s": 2.0, "duration_s": 3.0}]}
    (run_dir / "scenario.yaml").write_text(yaml.safe_dump(scenario))
    summary = json.loads((run_dir / "summary.json").read_text())
    summary["sync"] = {"behavior": "cyclic_pursuit", "t_b": [6.0] * 5, "t_star": [7.0, 7.0, 7.5, 8.0, 8.25], "delta_s": 1.25,
                       "delta_censored": False, "concluded": 5, "n_robots": 5}
    (run_dir / "summary.json").write_text(json.dumps(summary))
    fig = plot_run(run_dir)
    from matplotlib.patches import Rectangle

    def x_extent(p):
        if isinstance(p, Rectangle):
            return round(p.get_x(), 6), round(p.get_x() + p.get_width(), 6)
        xy = np.asarray(p.get_xy())
        return round(float(xy[:, 0].min()), 6), round(float(xy[:, 0].max()), 6)

    for ax in fig.axes:
        spans = [x_extent(p) for p in ax.patches if isinstance(p, Rectangle) or hasattr(p, "get_xy")]
        assert (2.0, 5.0) in spans, f"{ax.get_ylabel()}: no shaded partition window"
    texts = [t.get_text() for ax in fig.axes for t in ax.texts]
    assert any("partition 0-1 | the rest" in t for t in texts)
    assert any("Δ = 1.25 s" in t for t in texts)
    s_axis = next(ax for ax in fig.axes if ax.get_ylabel() == "s per robot")
    marks = np.vstack([c.get_offsets() for c in s_axis.collections if len(c.get_offsets()) == 5])
    np.testing.assert_allclose(sorted(marks[:, 0]), [7.0, 7.0, 7.5, 8.0, 8.25])
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "partition" in legend and "t_GT" in legend


def test_render_draws_no_ray_before_a_robots_first_reading(tmp_path):
    run_dir = write_run(tmp_path / "ring", beliefs="columns")
    # every robot's first ToF reading at 5 s (robots.csv holds a value from t = 0 regardless)
    np.savez_compressed(run_dir / "tof.npz", **{k: v for i in range(5) for k, v in
                                                ((f"time_s_{i}", np.array([5.0, 5.1])), (f"tof_m_{i}", np.array([0.3, 0.3])))})
    out = render_gif(run_dir, tmp_path / "r.gif", max_frames=4, fps=5)
    with Image.open(out) as im:
        frames = []
        for k in range(im.n_frames):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB")).astype(int))
    frames = [f[:-70] for f in frames]  # the arena: the colour legend takes the bottom 0.75 in (60 px at 80 dpi)
    red = [((f[..., 0] > 180) & (f[..., 1] < 80) & (f[..., 2] < 80)).sum() for f in frames]
    assert red[0] == 0 and red[-1] > 10  # robot 0's detecting ray only once it has read its sensor
    green = np.array([0x2C, 0xA0, 0x2C])
    last = frames[-1]
    assert (np.abs(last - green).sum(axis=-1) < 40).sum() > 50  # bodies filled by b (cyclic pursuit) at the end
