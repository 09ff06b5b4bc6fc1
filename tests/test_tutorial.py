"""docs/tutorial.md, executed as written: its files are saved into a fresh folder and each of its
commands is run there, in the order of the page; each must exit 0."""

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
TUTORIAL = ROOT / "docs" / "tutorial.md"
BLOCK = re.compile(r"(?:<!-- file: (?P<file>\S+) -->\n)?```(?P<lang>\w*)\n(?P<body>.*?)```", re.S)


def blocks():
    return [(m["file"], m["lang"], m["body"]) for m in BLOCK.finditer(TUTORIAL.read_text(encoding="utf-8"))]


def commands():
    return [line.strip() for _, lang, body in blocks() if lang == "bash" for line in body.splitlines()
            if line.strip() and not line.strip().startswith("#")]


def test_the_tutorial_protocol_is_the_shipped_example():
    files = {name: body for name, _, body in blocks() if name}
    assert files["myproto.py"] == (ROOT / "protocols" / "examples" / "majority.py").read_text(encoding="utf-8")
    assert {"myproto.py", "majority.yaml", "compare.yaml", "compare.py"} <= set(files)


def test_tutorial_runs_as_written(tmp_path):
    for name, _, body in blocks():
        if name:
            (tmp_path / name).write_text(body, encoding="utf-8")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    ran = []
    for command in commands():
        args = shlex.split(command)
        assert args[0] in ("syncsbc", "python"), command
        if args[0] == "python":
            args[0] = sys.executable
        done = subprocess.run(args, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900)
        assert done.returncode == 0, f"{command}\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
        ran.append((command, done.stdout))
    out = dict(ran)
    assert "valid" in out["syncsbc check myproto:MajorityVote --examples 10"].splitlines()[-1]
    assert (tmp_path / "runs" / "majority" / "summary.json").is_file()
    table = out["python compare.py"]
    for stack in ("myproto:MajorityVote", "esb", "esi"):
        assert stack in table
    assert (tmp_path / "compare.png").stat().st_size > 1000
