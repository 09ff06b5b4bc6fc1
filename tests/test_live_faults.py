"""Faults live: robot processes SIGKILLed and restarted (with and without state), a partition applied and
healed, the kit's invariants on what the robots handled; and every run stops all of its processes itself,
at its end, on Ctrl-C and when a robot process dies unplanned.

One recording (8 ESB robots, 40 s, the oracle on 100-sample windows) serves every test; live runs go at
4x real time (10 s of wall time each).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from syncsbc.live.invariants import check_logs
from syncsbc.live.log import read_log
from syncsbc.protocols.registry import make_stack
from syncsbc.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCALE = 4
BASE = """\
name: live-faults
seed: 0
duration_s: 40
robots:
  count: 8
  placement: {kind: grid, dx_m: 0.38, dy_m: 0.7}
behavior:
  schedule:
    - controller: A1
classifier:
  model: oracle
  oracle: {accuracy: 0.95, spread: 0.3}
  window: 100
protocol:
  stack: esb
network:
  radius_m: 0.8
"""
FAULTS = """\
faults:
  partitions:
    - {start_s: 18, duration_s: 10, groups: [[0, 1, 2, 3], [4, 5, 6, 7]]}
  crashes:
    - {robot: 2, at_s: 24, restart_after_s: 3, keep_state: true}
    - {robot: 5, at_s: 26, restart_after_s: 3, keep_state: false}
"""


def alive(pid: int) -> bool:
    """Whether ``pid`` is a live robot process (not a zombie, not a reused pid)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
        cmd = Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z" and b"syncsbc.live.robot" in cmd


def children_of(pid: int) -> list[int]:
    found = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                if int((p / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                    found.append(int(p.name))
            except (OSError, IndexError, ValueError):
                continue
    return found


def live(*args, cwd):
    return subprocess.run([sys.executable, "-m", "syncsbc", "live", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=600)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    base = tmp_path_factory.mktemp("faults")
    (base / "faults.yaml").write_text(BASE + FAULTS)
    (base / "calm.yaml").write_text(BASE)
    done = live("faults.yaml", "--time-scale", str(SCALE), "--json", "--out", "out", cwd=base)
    assert done.returncode == 0, done.stderr
    return base


def info(run) -> dict:
    return json.loads((run / "out" / "live.json").read_text())


def rows(run, name="messages.csv"):
    lines = (run / "out" / name).read_text().splitlines()
    head = lines[0].split(",")
    return [dict(zip(head, line.split(","))) for line in lines[1:]]


def test_killed_robots_come_back_with_and_without_their_state(run):
    faults = info(run)["processes"]["faults"]
    assert [(r, e) for _, r, e in faults] == [(2, "crash"), (5, "crash"), (2, "restart"), (5, "restart")]
    for (t, _, _), want in zip(faults, (24, 26, 27, 29)):
        assert want <= t <= want + 2.0  # run seconds; the supervisor polls every 20 ms of real time
    boots = {r: [rec for rec in read_log(run / "out" / "live" / f"robot-{r}.jsonl") if rec[0] == "boot"] for r in (2, 5)}
    assert [b[2] for b in boots[2]] == [0, 1] and boots[2][1][3] is True and isinstance(boots[2][1][4], int)
    assert [b[2] for b in boots[5]] == [0, 1] and boots[5][1][4] is None  # fresh: nothing restored
    down = {r: (faults[k][0], faults[k + 2][0]) for k, r in ((0, 2), (1, 5))}
    delivered = [(float(x["time_s"]), int(x["receiver"])) for x in rows(run) if x["event"] == "deliver"]
    for r, (a, b) in down.items():
        assert not [t for t, j in delivered if j == r and a < t < b]  # a dead process hears nothing
        assert [t for t, j in delivered if j == r and t > b]  # and hears again once back
    crashed = [x for x in rows(run) if x["reason"] == "crashed"]
    assert crashed and {int(x["receiver"]) for x in crashed} | {int(x["sender"]) for x in crashed} >= {2, 5}
    summary = json.loads((run / "out" / "summary.json").read_text())
    assert [(f["robot"], f["event"]) for f in summary["robot_faults"]] == [(2, "crash"), (5, "crash"), (2, "restart"), (5, "restart")]


def test_a_partition_is_applied_and_healed(run):
    group = lambda r: int(r) // 4  # noqa: E731
    journal = rows(run)
    sent = {x["msg_id"]: float(x["time_s"]) for x in journal if x["event"] == "send"}
    cut = [x for x in journal if x["reason"] == "partition"]
    assert cut and all(18 <= sent[x["msg_id"]] < 28 and group(x["sender"]) != group(x["receiver"]) for x in cut)
    across = [sent[x["msg_id"]] for x in journal if x["event"] == "deliver" and group(x["sender"]) != group(x["receiver"])]
    assert [t for t in across if t < 18] and [t for t in across if t >= 28]  # before, and once healed
    assert not [t for t in across if 18 <= t < 28]


def test_the_kits_invariants_hold_on_the_live_run_and_catch_a_tampered_one(run, tmp_path):
    inv = info(run)["invariants"]
    assert inv["events"] > 1000 and inv["violations"] == []
    sc = load_scenario(run / "out" / "scenario.yaml")
    factory = lambda r: make_stack(sc.protocol, r, 3)  # noqa: E731
    for r in range(8):
        lines = (run / "out" / "live" / f"robot-{r}.jsonl").read_text().splitlines()
        if r == 4:  # the log says robot 4 once formed a belief its protocol never formed
            k = next(i for i, line in enumerate(lines) if line.startswith('["ev"') and '"predict"' in line)
            rec = json.loads(lines[k])
            rec[4] = [["b", [0, 1, 0]], *rec[4]]
            lines[k] = json.dumps(rec)
        (tmp_path / f"robot-{r}.jsonl").write_text("\n".join(lines) + "\n")
    report = check_logs(tmp_path, 8, factory, 3)
    assert [(v.robot, v.check) for v in report.violations] == [(4, "deterministic")]


def test_no_process_outlives_its_run(run):
    pids = info(run)["processes"]["pids"]
    assert len(pids) == 10  # 8 robots and the 2 restarts, loaded ahead
    assert not [p for p in pids if alive(p)]


def _terminal_sigint() -> None:
    """In the child before exec: Ctrl-C's default disposition, as a terminal's foreground job has it. A
    process that starts with SIGINT ignored (inherited: something in this test worker may have ignored
    it) keeps it ignored, Python installs no KeyboardInterrupt handler, and the signal would be lost."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start_and_wait(run, out):
    proc = subprocess.Popen([sys.executable, "-m", "syncsbc", "live", "calm.yaml", "--recording", "out/recorded",
                             "--no-check", "--out", out], cwd=run, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, preexec_fn=_terminal_sigint)
    deadline = time.monotonic() + 300
    logs = [run / out / "live" / f"robot-{r}.jsonl" for r in range(8)]
    while not all(p.is_file() and '"boot"' in p.read_text() for p in logs):
        assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read() if proc.poll() else "timeout"
        time.sleep(0.2)
    robots = [p for p in children_of(proc.pid) if alive(p)]
    assert len(robots) == 8
    return proc, robots


def test_ctrl_c_stops_every_robot(run):
    proc, robots = _start_and_wait(run, "int")
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert not [p for p in robots if alive(p)]


def test_a_robot_process_dying_unplanned_ends_the_run(run):
    proc, robots = _start_and_wait(run, "dead")
    os.kill(robots[3], signal.SIGKILL)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 1 and "stopped" in err and "Traceback" not in err
    assert not [p for p in robots if alive(p)]


def test_netem_delay_inside_a_network_namespace(request):
    """Optional: Linux ``tc netem`` on the loopback of a fresh network namespace adds its delay to the
    models'. Skipped where namespaces or the netem qdisc are not available."""
    probe = subprocess.run(["unshare", "-n", "sh", "-c", "ip link set lo up && tc qdisc add dev lo root netem delay 1ms"],
                           capture_output=True, text=True)
    if probe.returncode != 0:
        pytest.skip(f"tc netem in a network namespace is not available here: {probe.stderr.strip() or probe.returncode}")
    run = request.getfixturevalue("run")
    cmd = (f"ip link set lo up && tc qdisc add dev lo root netem delay 25ms && {sys.executable} -m syncsbc live "
           "calm.yaml --recording out/recorded --mode asyncio --time-scale 4 --no-check --out netem")
    done = subprocess.run(["unshare", "-n", "sh", "-c", cmd], cwd=run, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    latency = json.loads((run / "netem" / "summary.json").read_text())["messages"]["latency_s"]
    assert latency["p50"] >= 0.01 + 4 * 0.025  # the model's 10 ms plus netem's 25 ms of real time, at 4x
