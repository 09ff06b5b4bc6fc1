"""The hostile-input corpus: malformed, extreme and malicious inputs, each with the answer it must get.

A case is a name, a ``setup(d)`` that writes its files into the case folder ``d`` (the current directory
while it runs), the CLI arguments, the exit code, and substrings the one error line must contain (the
file and the field). ``driver.py`` runs them; ``tests/test_hostile.py`` checks the answers.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
EXAMPLE = REPO / "scenarios" / "examples" / "aggregation-a1.yaml"
WEIGHTS = REPO / "syncsbc" / "learn" / "weights" / "tcn-default.safetensors"

#: A cheap valid scenario: oracle classifier, 2 s.
QUICK = "include: base.yaml\nduration_s: 2\nclassifier: {model: oracle}\n"


@dataclass
class Case:
    name: str
    setup: Callable[[Path], None]
    argv: list[str]
    code: int = 2
    says: tuple[str, ...] = ()  #: substrings of the error line (file and field)
    outputs: tuple[str, ...] = ()  #: paths (relative to the case folder) the case may write under
    needs_run: bool = False  #: copy the shared run directory to ./run first
    group: str = "scenario"
    lines: int = 1  #: lines of stderr (the error line)
    tags: dict = field(default_factory=dict)


def write(name: str, text: str | bytes) -> Callable[[Path], None]:
    def setup(d: Path) -> None:
        p = d / name
        p.parent.mkdir(parents=True, exist_ok=True)
        (p.write_bytes if isinstance(text, bytes) else p.write_text)(text)
        shutil.copy(EXAMPLE, d / "base.yaml")

    return setup


def files(**named: str | bytes) -> Callable[[Path], None]:
    def setup(d: Path) -> None:
        shutil.copy(EXAMPLE, d / "base.yaml")
        for name, text in named.items():
            p = d / name.replace("__", "/")
            p.parent.mkdir(parents=True, exist_ok=True)
            (p.write_bytes if isinstance(text, bytes) else p.write_text)(text)

    return setup


def _nest(depth: int) -> str:
    return "protocol:\n  params:\n    a: " + "[" * depth + "]" * depth + "\n"


def _bomb(levels: int = 9, width: int = 9) -> str:
    lines = ["a0: &a0 [" + ", ".join(["x"] * width) + "]"]
    for i in range(1, levels):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * width) + "]")
    return "\n".join(lines) + "\n"


def _bomb_in_params() -> str:
    body = _bomb().replace("\n", "\n    ")
    return "include: base.yaml\nprotocol:\n  stack: plug:Good\n  params:\n    " + body


def _poses(n: int, overlap: bool) -> str:
    side = int(n**0.5) + 1
    poses = [{"x_m": round(0.2 + 0.2 * (k % side), 3), "y_m": round(0.2 + 0.2 * (k // side), 3)} for k in range(n)]
    if overlap:
        poses[-1] = {"x_m": poses[-2]["x_m"] + 0.01, "y_m": poses[-2]["y_m"]}
    w = 0.2 * side + 0.4
    return json.dumps({"robots": {"count": n, "placement": {"kind": "explicit", "poses": poses}},
                       "arena": {"width_m": w, "height_m": w}, "duration_s": 1, "protocol": {"stack": "none"}})


PLUGIN = '''
import numpy as np
from syncsbc.protocols.base import Protocol, ProtocolView


class Good(Protocol):
    def __init__(self, robot_id, n_classes, threshold: float = 0.5, rounds: int = 3):
        super().__init__(robot_id, n_classes)

    def on_prediction(self, now, p):
        return []

    def view(self):
        z = np.zeros(self.n_classes)
        return ProtocolView(z, z, z, z)


class Needs(Good):
    def __init__(self, robot_id, n_classes, k: int):
        super().__init__(robot_id, n_classes)


class Abstract(Protocol):
    pass


class NotAProtocol:
    pass
'''


def plugin(stack: str, params: str = "{}") -> Callable[[Path], None]:
    return files(**{"sc.yaml": f"include: base.yaml\nprotocol: {{stack: {stack}, params: {params}}}\n", "plug.py": PLUGIN,
                    "raises.py": "raise RuntimeError('boom at import')\n", "exits.py": "raise SystemExit(3)\n"})


def scenario_cases() -> list[Case]:
    v = ["scenario", "validate", "sc.yaml"]
    c = [
        Case("dup-key", write("sc.yaml", "duration_s: 5\nseed: 1\nduration_s: 6\n"), v, says=("sc.yaml", "duplicate key 'duration_s'", "line 3")),
        Case("dup-key-nested", write("sc.yaml", "robots:\n  count: 4\n  count: 5\n"), v, says=("sc.yaml", "duplicate key 'count'")),
        Case("deep-list-20000", write("sc.yaml", "a: " + "[" * 20000 + "]" * 20000 + "\n"), v, says=("sc.yaml", "nest")),
        Case("deep-map-200", write("sc.yaml", "".join("  " * i + "k:\n" for i in range(200))), v, says=("sc.yaml", "nest")),
        Case("deep-in-params", write("sc.yaml", _nest(5000)), v, says=("sc.yaml", "nest")),
        Case("alias-bomb", write("sc.yaml", _bomb()), v, says=("sc.yaml", "expands to more than")),
        Case("alias-bomb-in-params", files(**{"sc.yaml": _bomb_in_params(), "plug.py": PLUGIN}), v, says=("sc.yaml", "expands to more than")),
        Case("params-100000-values", files(**{"sc.yaml": "include: base.yaml\nprotocol:\n  stack: plug:Good\n  params:\n    rounds: ["
                                              + ", ".join(["1"] * 100000) + "]\n", "plug.py": PLUGIN}), v,
             says=("sc.yaml", "protocol.params", "more than 10000")),
        Case("recursive-alias", write("sc.yaml", "a: &a [*a]\n"), v, says=("sc.yaml", "recursive alias")),
        Case("tag-binary", write("sc.yaml", "description: !!binary aGVsbG8=\n"), v, says=("sc.yaml", "!!binary")),
        Case("tag-python", write("sc.yaml", "description: !!python/object/apply:os.system [touch pwned]\n"), v, says=("sc.yaml", "python/object")),
        Case("tag-set", write("sc.yaml", "description: !!set {a, b}\n"), v, says=("sc.yaml", "!!set")),
        Case("huge-int", write("sc.yaml", "seed: " + "9" * 5000 + "\n"), v, says=("sc.yaml", "integer")),
        Case("latin-1", write("sc.yaml", "description: caf\xe9\n".encode("latin-1")), v, says=("sc.yaml", "not UTF-8", "line 1")),
        Case("nul-bytes", write("sc.yaml", b"seed: 1\x00\x00\n"), v, says=("sc.yaml", "NUL")),
        Case("top-level-list", write("sc.yaml", "- 1\n- 2\n"), v, says=("sc.yaml", "mapping")),
        Case("too-large", write("sc.yaml", "description: '" + "x" * (5 * 1024 * 1024) + "'\n"), v, says=("sc.yaml", "larger than")),
        Case("include-self", write("sc.yaml", "include: sc.yaml\n"), v, says=("sc.yaml", "include cycle")),
        Case("include-cycle", files(**{"sc.yaml": "include: a.yaml\n", "a.yaml": "include: b.yaml\n", "b.yaml": "include: a.yaml\n"}), v,
             says=("include cycle", "a.yaml -> b.yaml -> a.yaml")),
        Case("include-chain-2000", lambda d: _chain(d, 2000), v, says=("include", "deeper than 16")),
        Case("include-missing", write("sc.yaml", "include: nowhere.yaml\n"), v, says=("nowhere.yaml", "not found")),
        Case("include-not-path", write("sc.yaml", "include: [1, 2]\n"), v, says=("sc.yaml", "include")),
        Case("name-dotdot", write("sc.yaml", "name: ../../x\n"), v, says=("sc.yaml", "name", "plain name")),
        Case("name-absolute", write("sc.yaml", "name: /tmp/evil\n"), v, says=("sc.yaml", "name", "plain name")),
        Case("name-slash", write("sc.yaml", "name: a/b\n"), v, says=("sc.yaml", "name")),
        Case("name-empty", write("sc.yaml", "name: ''\n"), v, says=("sc.yaml", "name")),
        Case("explicit-30000-overlap", write("sc.yaml", _poses(30000, overlap=True)), v, says=("sc.yaml", "robots.placement.poses", "overlap")),
        Case("plugin-missing-module", plugin("nomodule:X"), v, says=("sc.yaml", "protocol.stack", "cannot import module 'nomodule'")),
        Case("plugin-missing-class", plugin("plug:Nothing"), v, says=("sc.yaml", "protocol.stack", "no class 'Nothing'")),
        Case("plugin-not-protocol", plugin("plug:NotAProtocol"), v, says=("sc.yaml", "protocol.stack", "not a subclass")),
        Case("plugin-abstract", plugin("plug:Abstract"), v, says=("sc.yaml", "protocol.stack", "abstract")),
        Case("plugin-unknown-param", plugin("plug:Good", "{bogus: 1}"), v, says=("sc.yaml", "protocol.params.bogus", "unknown parameter")),
        Case("plugin-wrong-type", plugin("plug:Good", "{threshold: abc}"), v, says=("sc.yaml", "protocol.params.threshold", "expected float")),
        Case("plugin-bool-for-int", plugin("plug:Good", "{rounds: true}"), v, says=("sc.yaml", "protocol.params.rounds")),
        Case("plugin-missing-required", plugin("plug:Needs"), v, says=("sc.yaml", "protocol.params.k", "required")),
        Case("plugin-raises-on-import", plugin("raises:X"), v, says=("sc.yaml", "protocol.stack", "RuntimeError")),
        Case("plugin-exits-on-import", plugin("exits:X"), v, says=("sc.yaml", "protocol.stack", "SystemExit")),
        Case("plugin-bad-reference", plugin("'a b:C'"), v, says=("sc.yaml", "protocol")),
        Case("plugin-run-missing-class", plugin("plug:Nothing"), ["run", "sc.yaml", "-q", "--out", "out"], says=("sc.yaml", "protocol.stack"),
             group="scenario"),
        Case("classifier-model-missing", write("sc.yaml", "include: base.yaml\nclassifier: {model: nope.safetensors}\nprotocol: {stack: esb}\n"), v,
             says=("sc.yaml", "classifier.model", "not found")),
        Case("bands-missing", write("sc.yaml", "metrics: {bands: nope.json}\n"), v, says=("sc.yaml", "metrics.bands", "not found")),
        Case("events-over-budget", write("sc.yaml", "robots: {count: 100000, placement: {kind: random}}\narena: {scale_with_robots: true}\nduration_s: 86400\n"),
             v, says=("sc.yaml", "events")),
        Case("memory-over-budget", write("sc.yaml", QUICK), v + ["--max-memory", "1MiB"], says=("sc.yaml", "memory", "--max-memory")),
        Case("max-memory-bogus", write("sc.yaml", QUICK), v + ["--max-memory", "lots"], says=("--max-memory",)),
        Case("count-true", write("sc.yaml", "robots: {count: true}\n"), v, says=("sc.yaml", "robots.count")),
        Case("confusion-nan", write("sc.yaml", "classifier: {model: oracle, oracle: {confusion: [[.nan, 0, 1], [0, 1, 0], [0, 0, 1]]}}\n"), v,
             says=("sc.yaml", "classifier.oracle.confusion.0.0", "finite")),
        Case("confusion-shape", write("sc.yaml", "classifier: {model: oracle, oracle: {confusion: [[1]]}}\n"), v, says=("sc.yaml", "confusion")),
        Case("output-rate-above-tick", write("sc.yaml", "output: {robots_rate_hz: 500}\n"), v, says=("sc.yaml", "output.robots_rate_hz", "tick")),
    ]
    numeric = {
        "duration_s": [".inf", "1e9", "-1", ".nan"],
        "sensor.rate_hz": ["1e9", ".inf"],
        "sensor.range_m": [".inf"],
        "physics.dt_s": ["1e-12", "0"],
        "protocol.step_s": ["1e-9"],
        "protocol.tau": [".nan", "2"],
        "network.radius_m": [".inf"],
        "network.latency": ["{model: constant, delay_s: .inf}"],
        "robots.max_speed_mps": [".inf"],
        "robots.max_omega_radps": ["1e308"],
        "arena.width_m": [".inf"],
        "robots.count": ["1000000", "-1", "1.5"],
        "seed": ["-1"],
        "control.rate_hz": ["1e9"],
        "metrics.rate_hz": ["0"],
    }
    for key, values in numeric.items():
        for value in values:
            parent, _, leaf = key.rpartition(".")
            text = f"{leaf}: {value}\n" if not parent else f"{parent}:\n  {leaf}: {value}\n"
            if key == "network.latency":
                text = f"network:\n  latency: {value}\n"
            field_name = "network.latency.delay_s" if key == "network.latency" else key
            c.append(Case(f"bound-{key}={value}", write("sc.yaml", text), v, says=("sc.yaml", field_name)))
    return c


def _chain(d: Path, n: int) -> None:
    for i in range(n):
        (d / f"inc{i}.yaml").write_text(f"include: inc{i + 1}.yaml\n")
    (d / f"inc{n}.yaml").write_text("seed: 1\n")
    (d / "sc.yaml").write_text("include: inc0.yaml\n")


def override_cases() -> list[Case]:
    base = ["scenario", "validate", "sc.yaml", "--set"]
    setup = write("sc.yaml", "include: base.yaml\n")
    c = [
        ("unclosed-list", "robots.count=[1,2", ("--set", "robots.count", "invalid YAML")),
        ("no-equals", "robots.count", ("--set", "key.path=value")),
        ("empty-key", "=3", ("--set", "empty key")),
        ("mapping-in-scalar", "seed=a: b: c", ("--set", "seed")),
        ("dup-key-flow", "arena={width_m: 1, width_m: 2}", ("--set", "duplicate key")),
        ("alias-bomb", "description=" + _bomb().replace("\n", " ").replace("a0: ", "[").rstrip() + "]", ("--set",)),
        ("deep-key", ".".join(["k"] * 100) + "=1", ("--set",)),
        ("index-out-of-range", "behavior.schedule.5.controller=A1", ("--set", "out of range")),
        ("index-not-number", "behavior.schedule.x.controller=A1", ("--set", "not a list index")),
        ("through-scalar", "seed.x=1", ("seed",)),
        ("unknown-key", "nothing.here=1", ("sc.yaml", "nothing", "unknown key")),
        ("seed-negative", "seed=-1", ("sc.yaml", "seed")),
        ("count-float", "robots.count=1.5", ("sc.yaml", "robots.count")),
        ("count-bool", "robots.count=false", ("sc.yaml", "robots.count")),
        ("name-path", "name=../../../etc", ("sc.yaml", "name", "plain name")),
        ("duration-inf", "duration_s=.inf", ("sc.yaml", "duration_s", "finite")),
        ("binary-value", "description=!!binary aGVsbG8=", ("--set", "!!binary")),
        ("python-tag", "description=!!python/name:os.system", ("--set", "python")),
    ]
    return [Case(f"set-{name}", setup, base + [text], says=says, group="override") for name, text, says in c]


def sweep_cases() -> list[Case]:
    dry = ["sweep", "sw.yaml", "--dry-run"]
    sc = "scenario: base.yaml\n"
    c = [
        ("latin-1", ("scenario: base.yaml\ndescription: caf\xe9\n").encode("latin-1"), ("sw.yaml", "not UTF-8")),
        ("seeds-1e9", sc + "seeds: 1000000000\n", ("sw.yaml", "seeds")),
        ("seeds-true", sc + "seeds: true\n", ("sw.yaml", "seeds")),
        ("seeds-list-huge", sc + "seeds: [" + ", ".join(str(i) for i in range(100001)) + "]\n", ("sw.yaml", "seeds")),
        ("grid-product", sc + "grid:\n" + "".join(f"  k{i}: [{', '.join(str(j) for j in range(10))}]\n" for i in range(6)), ("sw.yaml", "runs")),
        ("binary-grid", sc + "grid: {duration_s: [!!binary aGVsbG8=]}\n", ("sw.yaml", "!!binary")),
        ("name-dotdot", "name: ../../x\n" + sc, ("sw.yaml", "name", "plain name")),
        ("name-absolute", "name: /tmp/x\n" + sc, ("sw.yaml", "name")),
        ("dup-key", sc + "seeds: 2\nseeds: 3\n", ("sw.yaml", "duplicate key")),
        ("deep", sc + "set: " + "[" * 10000 + "]" * 10000 + "\n", ("sw.yaml", "nest")),
        ("alias-bomb", sc + _bomb(), ("sw.yaml", "expands")),
        ("zip-mismatch", sc + "zip: {robots.count: [4, 5], seed: [1]}\n", ("sw.yaml", "zip")),
        ("base-missing", "scenario: nowhere.yaml\n", ("nowhere.yaml", "not found")),
        ("base-invalid", "scenario: bad.yaml\n", ("bad.yaml", "duration_s")),
        ("grid-unknown-key", sc + "grid: {nothing.here: [1, 2]}\n", ("sw.yaml", "nothing")),
        ("not-mapping", "- 1\n", ("sw.yaml", "mapping")),
    ]
    out = []
    for name, text, says in c:
        extra = {"bad.yaml": "duration_s: .inf\n"} if name == "base-invalid" else {}
        out.append(Case(f"sweep-{name}", files(**{"sw.yaml": text}, **extra), dry, says=says, group="sweep"))
    out.append(Case("tune-latin-1", files(**{"tu.yaml": ("scenario: base.yaml\nstrategies: [sample_hold]\ndescription: caf\xe9\n").encode("latin-1")}),
                    ["tune", "tu.yaml", "--trials", "1"], says=("tu.yaml", "not UTF-8"), group="sweep"))
    out.append(Case("tune-seeds-1e9", files(**{"tu.yaml": "scenario: base.yaml\nseeds: 1000000000\n"}),
                    ["tune", "tu.yaml", "--trials", "1"], says=("tu.yaml", "seeds"), group="sweep"))
    out.append(Case("tune-dup-key", files(**{"tu.yaml": "scenario: base.yaml\nseeds: 1\nseeds: 2\n"}),
                    ["tune", "tu.yaml", "--trials", "1"], says=("tu.yaml", "duplicate key"), group="sweep"))
    return out


def store_cases() -> list[Case]:
    def store(lines: bytes) -> Callable[[Path], None]:
        return files(**{"sw.yaml": "scenario: base.yaml\nset: {duration_s: 1}\n", "st__results.jsonl": lines})

    dry = ["sweep", "sw.yaml", "--dry-run", "--out", "st"]
    c = [
        ("list-record", b"[]\n", ("results.jsonl", "line 1", "record")),
        ("no-id", b'{"summary": {}}\n', ("results.jsonl", "line 1", "id")),
        ("id-number", b'{"id": 5}\n', ("results.jsonl", "id")),
        ("params-list", b'{"id": "a", "params": [1]}\n', ("results.jsonl", "params")),
        ("summary-string", b'{"id": "a", "summary": "x"}\n', ("results.jsonl", "summary")),
        ("latin-1", b'{"id": "caf\xe9"}\n', ("results.jsonl", "line 1", "UTF-8")),
        ("not-json", b'{"id": \n', ("results.jsonl", "line 1", "JSON")),
        ("deep-json", b"[" * 100000 + b"]" * 100000 + b"\n", ("results.jsonl", "line 1")),
        ("second-line-bad", b'{"id": "a"}\n7\n', ("results.jsonl", "line 2")),
    ]
    out = [Case(f"store-{name}", store(data), dry, says=says, group="store") for name, data, says in c]
    out.append(Case("store-torn-last-line", store(b'{"id": "a"}\n{"id": "b", "summ'), dry, code=0, lines=-1, group="store"))
    return out


def rundir_cases() -> list[Case]:
    def broken(**named: str | bytes) -> Callable[[Path], None]:
        def setup(d: Path) -> None:
            for name, text in named.items():
                p = d / "run" / name
                (p.write_bytes if isinstance(text, bytes) else p.write_text)(text)

        return setup

    plot = ["plot", "run", "--out", "run/m.png"]
    render = ["render", "run", "--out", "run/r.gif", "--max-frames", "2"]
    c = [
        ("summary-latin-1", broken(**{"summary.json": b'{"name": "caf\xe9"}'}), plot, ("summary.json", "UTF-8")),
        ("summary-not-json", broken(**{"summary.json": "{"}), plot, ("summary.json", "JSON")),
        ("summary-list", broken(**{"summary.json": "[]"}), plot, ("summary.json", "object")),
        ("summary-deep", broken(**{"summary.json": "[" * 100000 + "]" * 100000}), plot, ("summary.json",)),
        ("summary-arena-string", broken(**{"summary.json": '{"arena_w_m": "wide", "arena_h_m": 1}'}), render, ("summary.json", "arena_w_m")),
        ("summary-duration-string", broken(**{"summary.json": '{"duration_s": "long"}'}), plot, ("summary.json", "duration_s")),
        ("summary-segments-bad", broken(**{"summary.json": '{"duration_s": 2, "segments": [1, 2]}'}), plot, ("summary.json", "segments.0")),
        ("scenario-latin-1", broken(**{"scenario.yaml": "name: caf\xe9\n".encode("latin-1")}), render, ("scenario.yaml", "UTF-8")),
        ("scenario-alias-bomb", broken(**{"scenario.yaml": _bomb()}), render, ("scenario.yaml", "expands")),
        ("scenario-radius-string", broken(**{"scenario.yaml": "robots: {radius_m: big}\n"}), render, ("scenario.yaml", "robots.radius_m")),
        ("robots-ragged", broken(**{"robots.csv": "time_s,robot,x_m,y_m,theta_rad,v_mps,omega_radps,tof_m,detected\n0,0,1,1,0,0,0,1\n"}),
         render, ("robots.csv", "line 2")),
        ("robots-extreme", broken(**{"robots.csv": "time_s,robot,x_m,y_m,theta_rad,v_mps,omega_radps,tof_m,detected\n0,0,1e300,1,0,0,0,1,0\n"}),
         render, ("robots.csv", "line 2", "x_m")),
        ("robots-text", broken(**{"robots.csv": "time_s,robot,x_m,y_m,theta_rad,v_mps,omega_radps,tof_m,detected\n0,0,left,1,0,0,0,1,0\n"}),
         render, ("robots.csv", "line 2", "x_m")),
        ("beliefs-ragged-p", broken(**{"beliefs.csv": "time_s,robot,P\n0,0,0.1;0.2;0.7\n0,1,0.5;0.5\n"}), plot, ("beliefs.csv", "line 3", "P")),
        ("metrics-no-columns", broken(**{"metrics.csv": "a,b\n1,2\n"}), plot, ("metrics.csv", "missing column")),
        ("metrics-latin-1", broken(**{"metrics.csv": "time_s,caf\xe9\n".encode("latin-1")}), plot, ("metrics.csv",)),
        ("render-dpi-0", broken(), ["render", "run", "--dpi", "0"], ("--dpi",)),
        ("render-dpi-20000", broken(), ["render", "run", "--dpi", "20000"], ("--dpi",)),
        ("render-fps-0", broken(), ["render", "run", "--fps", "0"], ("--fps",)),
        ("plot-out-is-dir", broken(), ["plot", "run", "--out", "run"], ("run", "directory")),
        ("plot-out-under-file", broken(), ["plot", "run", "--out", "run/summary.json/x.png"], ("summary.json", "not a directory")),
        ("render-out-under-file", broken(), ["render", "run", "--out", "run/summary.json/x.gif"], ("summary.json", "not a directory")),
        ("calibrate-out-under-file", broken(), ["calibrate", "run", "--out", "run/summary.json/b.json"], ("summary.json", "not a directory")),
        ("not-a-run", lambda d: (d / "run").mkdir(exist_ok=True), ["plot", "empty"], ("empty", "not found")),
    ]
    return [Case(f"rundir-{name}", setup, argv, says=says, needs_run=True, group="rundir") for name, setup, argv, says in c]


def out_cases() -> list[Case]:
    run = ["run", "sc.yaml", "-q", "--out"]
    quick = write("sc.yaml", QUICK)
    return [
        Case("out-is-file", files(**{"sc.yaml": QUICK, "taken": "x"}), run + ["taken"], says=("taken", "not a directory"), group="out"),
        Case("out-under-file", files(**{"sc.yaml": QUICK, "taken": "x"}), run + ["taken/run"], says=("taken/run", "not a directory"), group="out"),
        Case("out-default-name-dotdot", write("sc.yaml", QUICK + "name: ../../escape\n"), ["run", "sc.yaml", "-q"], says=("sc.yaml", "name"), group="out"),
        Case("out-valid-run", quick, run + ["out"], code=0, lines=-1, outputs=("out",), group="out"),
    ]


def _checkpoint(mutate=None, text: str | None = None, drop: bool = False, raw: bytes | None = None) -> Callable[[Path], None]:
    def setup(d: Path) -> None:
        shutil.copy(EXAMPLE, d / "base.yaml")
        (d / "sc.yaml").write_text("include: base.yaml\nduration_s: 1\nclassifier: {model: ck.safetensors}\nprotocol: {stack: esb}\n")
        if raw is not None:
            (d / "ck.safetensors").write_bytes(raw)
            return
        from safetensors import safe_open
        from safetensors.torch import save_file

        with safe_open(str(WEIGHTS), framework="pt") as f:
            meta = f.metadata()
            state = {k: f.get_tensor(k) for k in f.keys()}
        header = json.loads(meta["syncsbc"])
        if mutate:
            mutate(header)
        if drop:
            state.pop(sorted(state)[0])
        save_file(state, str(d / "ck.safetensors"), metadata={"syncsbc": text if text is not None else json.dumps(header)})

    return setup


def _set(path: str, value):
    def mutate(h: dict) -> None:
        node = h
        keys = path.split(".")
        for k in keys[:-1]:
            node = node[k]
        node[keys[-1]] = value

    return mutate


def checkpoint_cases() -> list[Case]:
    run = ["run", "sc.yaml", "-q", "--out", "out"]
    c = [
        ("width-200000", _checkpoint(_set("model.width", 200000)), ("ck.safetensors", "header.model.width")),
        ("width-64", _checkpoint(_set("model.width", 64)), ("ck.safetensors", "shape")),
        ("window-negative", _checkpoint(_set("window", -5)), ("ck.safetensors", "header.window")),
        ("stride-bool", _checkpoint(_set("stride", True)), ("ck.safetensors", "header.stride")),
        ("rate-huge", _checkpoint(_set("sample_rate_hz", 1e300)), ("ck.safetensors", "header.sample_rate_hz")),
        ("std-zero", _checkpoint(_set("normalisation.std_m", 0)), ("ck.safetensors", "header.normalisation.std_m")),
        ("classes-int", _checkpoint(_set("classes", 3)), ("ck.safetensors", "classes")),
        ("arch-unknown", _checkpoint(_set("model.arch", "gpt")), ("ck.safetensors", "architecture")),
        ("deep-header", _checkpoint(text='{"a":' * 5000 + "1" + "}" * 5000), ("ck.safetensors", "nests deeper")),
        ("header-not-json", _checkpoint(text="{not json"), ("ck.safetensors", "JSON")),
        ("tensor-missing", _checkpoint(drop=True), ("ck.safetensors", "missing")),
        ("truncated", _checkpoint(raw=WEIGHTS.read_bytes()[:1000]), ("ck.safetensors", "truncated or corrupt")),
        ("not-a-checkpoint", _checkpoint(raw=b"hello world, not weights"), ("ck.safetensors",)),
        ("huge-header-length", _checkpoint(raw=(2**62).to_bytes(8, "little") + b"{}"), ("ck.safetensors",)),
        ("version", _checkpoint(_set("format_version", 99)), ("ck.safetensors", "version")),
    ]
    return [Case(f"checkpoint-{name}", setup, run, says=says, group="checkpoint") for name, setup, says in c]


def all_cases() -> list[Case]:
    cases = scenario_cases() + override_cases() + sweep_cases() + store_cases() + rundir_cases() + out_cases() + checkpoint_cases()
    names = [c.name for c in cases]
    assert len(names) == len(set(names)), "case names must be unique"
    return cases
