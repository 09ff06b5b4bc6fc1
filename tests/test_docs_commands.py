"""Every command block of README.md and docs/*.md runs as written.

What is executed: each fenced ```bash / ```sh / ```console block and each ```python block of README.md and
of docs/*.md (docs/report/ holds generated reports and is not read). A bash block is split into commands
(backslash continuations joined, comment lines skipped, a ``$ `` prompt stripped, a here-document kept with
the command that opens it) and each runs through ``bash -e`` in the order of the page; a python block runs
in a fresh interpreter. Both run in a scratch directory holding links to the repository's scenarios/ and
protocols/ (and an empty syncsbc/... folder where a documented command writes a shipped file), with the
installed ``syncsbc`` on PATH and CI=true, so nothing is written into the checkout. Each test item is one
block, except where JOINED says a block uses what the block before it wrote (they run in one item, in order).

Not run: ``pip install ...`` (the README's install; .ci/run performs it; after ``pip install ... &&`` the rest
of the line is run), ``python -m pytest ...`` (the suite itself), python blocks whose first line is
``# fragment ...`` (wiring shown inside the kernel, not a program), and the pages other tests execute as
written (DELEGATED: docs/results.md with checks on what it prints, docs/tutorial.md with its saved files).

Shortening: the one mechanism is SHORTER, a table of (regex on the command or python source -> substitutions
and extra arguments), applied before a command runs; every command still runs, only with a shorter
simulation, fewer seeds or epochs, or fewer examples. A command that no rule shortens must finish within
UNSHORTENED_S; when it does not, the failure says to add a rule. The commands actually run are printed
(``pytest -s`` shows them). A block holding a compound command (a ``for`` loop, ``case``, ...) runs as one
script, with the substitutions of its rule applied to the whole text. The dataset and training recipes of docs/classifier.md are HEAVY (marked slow):
CI runs them too, in SHORTER's form.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = ["README.md", *sorted(f"docs/{p.name}" for p in (ROOT / "docs").glob("*.md"))]
DELEGATED = {"docs/results.md": "tests/test_docs_results.py", "docs/tutorial.md": "tests/test_tutorial.py"}
LANGS = {"bash": "bash", "sh": "bash", "console": "bash", "python": "python"}
SCRIPT = re.compile(r"^\s*(for|while|until|if|case)\s", re.M)  # a compound command: the block is one script
FENCE = re.compile(r"^```(\w+)[^\n]*\n(.*?)^```", re.M | re.S)
# (page, block index) -> the block reads what the previous block of the page wrote: run both in one item.
JOINED = {("docs/classifier.md", 4)}
# Items that simulate datasets and train models (docs/classifier.md's recipes) are the slowest even shortened
# (about 2 and 3 CPU-minutes on a loaded 2-core machine): marked slow, and run in CI in SHORTER's form.
HEAVY = {("docs/classifier.md", 0), ("docs/classifier.md", 3)}
UNSHORTENED_S = 60  # a command without a rule must be this quick (seconds of wall time)
SHORTENED_S = 300  # limit for a shortened command


@dataclass(frozen=True)
class Rule:
    """Commands matching ``match`` get ``subs`` (regex -> replacement) applied, then ``extra`` appended."""

    match: str
    why: str
    subs: tuple[tuple[str, str], ...] = ()
    extra: str = ""


DATAGEN = ((r"--seeds [\d,]+", "--seeds 0"), (r"--robots [\d:]+", "--robots 3"), (r"--variants \d+", "--variants 1"),
           (r"--duration 300", "--duration 250"), (r"--unconverged \w+", ""), (r"--controllers \S+", ""))
SEEDS = ((r"for s in 0 1 2;", "for s in 0;"), (r"for s in 0 1;", "for s in 0;"), (r'seeds="0 1 2"', 'seeds="0"'),
         (r'seeds="0 1"', 'seeds="0"'))
SHORTER = [
    Rule(r"^syncsbc run ", "5 simulated seconds", extra="--set duration_s=5"),
    Rule(r"^syncsbc sweep ", "5 simulated seconds per run", subs=((r"--set duration_s=\d+", ""),),
         extra="--set duration_s=5"),
    Rule(r"^syncsbc reproduce ", "the CI form", extra="--quick"),
    Rule(r"^syncsbc check ", "5 examples per check", extra="--examples 5"),
    Rule(r"^syncsbc tune ", "one trial per rule of 30 simulated seconds", subs=((r"--trials \d+", ""),),
         extra="--trials 1 --set duration_s=30"),
    # datasets: one seed of 3 robots, unconverged episodes kept, at most 250 s (the bundled model's window is
    # 600 samples at 22 Hz: 250 s leaves the test split one even after --min-start 60); data/sbc8 keeps all 9
    # controllers (later commands pick some of them), the other datasets are of A1, C1 and D1 only
    Rule(r"^syncsbc datagen data/(?!sbc8 )", "one seed of 3 robots running A1, C1 or D1, 250 s at most, one variant",
         subs=DATAGEN, extra="--unconverged keep --controllers A1,C1,D1"),
    Rule(r"^syncsbc datagen ", "one seed of 3 robots, 250 s at most", subs=DATAGEN, extra="--unconverged keep"),
    Rule(r"^syncsbc (train|compare-models) ", "one epoch of a narrow model on few windows, two seeds at most",
         subs=((r"--epochs \d+", ""), (r"--width \d+", ""), (r"--train-stride \d+", ""),
               (r"--seeds [\d,]+", "--seeds 0,1")),
         extra="--epochs 1 --width 8 --train-stride 2400"),
    Rule(r"^syncsbc evaluate .*--conditions ", "the paper-arena condition only, one episode of D1, 120 s",
         subs=((r"--seeds [\d,]+", ""),),
         extra='--only "paper arena 1.71 x 1.42 m" --seeds 1000 --duration 120 --controllers D1'),
    Rule(r"duration_s=90", "9 simulated seconds", subs=((r"duration_s=90", "duration_s=9"),)),
    # calibration recipes of docs/metrics.md (scripts: loops over scenarios and seeds): one seed per scenario;
    # the 100- and 1000-robot ones with 20 and 30 robots, each run just past its annotated stabilization time
    # (the 1000-robot recipe keeps both seeds: its annotations name both)
    Rule(r"runs/scale100/", "one seed, 20 and 30 robots instead of 100 and 1000, runs just past the annotations",
         subs=SEEDS[2:] + ((r"robots\.count=100\b", "robots.count=20"), (r"robots\.count=1000\b", "robots.count=30"),
                       (r"duration_s=400", "duration_s=160"), (r"duration_s=1500", "duration_s=520"))),
    Rule(r"runs/scale10000/", "one seed, 30 robots instead of 10,000, 10 simulated seconds",
         subs=SEEDS[1:2] + ((r"robots\.count=10000\b", "robots.count=30"), (r"duration_s=100\b", "duration_s=10"))),
    Rule(r"runs/(examples|size)", "one seed per scenario, 60 simulated seconds (past every annotation)",
         subs=SEEDS + ((r'(syncsbc run "\$f" --seed "\$s")', r"\1 --set duration_s=60"),)),
    Rule(r"duration_s=60", "5 simulated seconds", subs=((r"duration_s=60", "duration_s=5"),)),
    Rule(r"^syncsbc live ", "20 run seconds at 4x real time", extra="--duration 20 --time-scale 4"),
]


def fenced(page: str) -> list[tuple[str, str]]:
    """(language, body) of every executed block of ``page``, in page order."""
    return [(LANGS[m[1]], m[2]) for m in FENCE.finditer((ROOT / page).read_text(encoding="utf-8")) if m[1] in LANGS]


def commands(body: str) -> list[str]:
    """The commands of a bash block: one per logical line, a here-document kept with its opening line."""
    out, lines, i = [], body.splitlines(), 0
    while i < len(lines):
        line = lines[i].strip()
        i += 1
        if not line or line.startswith("#"):
            continue
        line = line.removeprefix("$ ")
        cmd = re.sub(r"\s+#\s.*$", "", line)
        while cmd.endswith("\\") and i < len(lines):
            cmd = cmd[:-1].rstrip() + " " + re.sub(r"\s+#\s.*$", "", lines[i].strip())
            i += 1
        heredoc = re.search(r"<<-?\s*'?(\w+)'?", cmd)
        if heredoc:
            body_lines = []
            while i < len(lines) and lines[i].strip() != heredoc[1]:
                body_lines.append(lines[i])
                i += 1
            i += 1
            cmd = "\n".join([cmd, *body_lines, heredoc[1]])
        out.append(cmd)
    return out


def shorten(code: str, script: bool = False) -> tuple[str, Rule | None]:
    """``code`` after the first rule of SHORTER that matches it (first line for a command), and that rule.

    A ``script`` (a block run whole) gets the rule's substitutions everywhere and no extra arguments."""
    for rule in SHORTER:
        if re.search(rule.match, code, re.M):
            if script:
                for pattern, repl in rule.subs:
                    code = re.sub(pattern, repl, code)
                return code, rule
            head, sep, rest = code.partition("\n")
            for pattern, repl in rule.subs:
                head, rest = re.sub(pattern, repl, head), re.sub(pattern, repl, rest)
            head = re.sub(r"\s{2,}", " ", head).rstrip()
            return (f"{head} {rule.extra}".rstrip() + sep + rest), rule
    return code, None


def not_run(cmd: str) -> str | None:
    """The command as run (a leading ``pip install ... &&`` dropped), or None for a command not run."""
    if cmd.startswith("pip install"):
        _, sep, rest = cmd.partition("&&")
        return rest.strip() if sep else None
    if re.match(r"python3? -m pytest\b", cmd):
        return None
    return cmd


def items() -> list[tuple[str, list[int]]]:
    found = []
    for page in PAGES:
        if page in DELEGATED:
            continue
        for k, _ in enumerate(fenced(page)):
            if (page, k) in JOINED and found and found[-1][0] == page:
                found[-1][1].append(k)
            else:
                found.append((page, [k]))
    return found


def scratch(tmp_path: Path, text: str) -> Path:
    """A working directory for documented commands: links to the inputs, and an empty folder for each shipped
    file of syncsbc/ that ``text`` writes (only then: a syncsbc/ folder there would shadow the package)."""
    for name in ("scenarios", "protocols"):
        (tmp_path / name).symlink_to(ROOT / name)
    for folder in set(re.findall(r"(?<![\w./-])(syncsbc/[\w/]+)/[\w.-]+\.(?:json|safetensors)", text)):
        (tmp_path / folder).mkdir(parents=True, exist_ok=True)
    return tmp_path


def environment() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.update(CI="true", MPLBACKEND="Agg", PATH=f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}")
    return env


def run_one(argv: list[str], shown: str, rule: Rule | None, cwd: Path, env: dict[str, str]) -> None:
    limit = SHORTENED_S if rule else UNSHORTENED_S
    try:
        done = subprocess.run(argv, cwd=cwd, env=env, capture_output=True, text=True, timeout=limit)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{shown}\nran over {limit} s: add a rule to SHORTER in {Path(__file__).name}")
    assert done.returncode == 0, f"{shown}\nexit {done.returncode}\n{done.stdout[-2000:]}\n{done.stderr[-3000:]}"
    print(f"ok ({rule.why if rule else 'as written'}): {shown}")


@pytest.mark.parametrize(("page", "blocks"), [
    pytest.param(p, b, id=f"{p}#{'+'.join(map(str, b))}", marks=[pytest.mark.slow] if (p, b[0]) in HEAVY else [])
    for p, b in items()])
def test_documented_block_runs(page, blocks, tmp_path):
    cwd, env = scratch(tmp_path, "".join(fenced(page)[k][1] for k in blocks)), environment()
    ran = 0
    for lang, body in (fenced(page)[k] for k in blocks):
        if lang == "python":
            if body.lstrip().startswith("# fragment"):
                continue
            code, rule = shorten(body)
            run_one([sys.executable, "-c", code], code, rule, cwd, env)
            ran += 1
            continue
        if SCRIPT.search(body):  # loops span lines: the block runs as one script, shortened as a whole
            code, rule = shorten(body, script=True)
            run_one(["bash", "-e", "-c", code], code, rule, cwd, env)
            ran += 1
            continue
        for cmd in commands(body):
            cmd = not_run(cmd)
            if cmd is None:
                continue
            cmd, rule = shorten(cmd)
            run_one(["bash", "-e", "-c", cmd], cmd, rule, cwd, env)
            ran += 1
    fragments_only = all(lang == "python" and body.lstrip().startswith("# fragment")
                         for lang, body in (fenced(page)[k] for k in blocks))
    assert ran or fragments_only, f"{page}: nothing of blocks {blocks} ran"


def test_every_page_with_blocks_is_covered():
    """A page's blocks are run here or by the test DELEGATED names, which reads that page."""
    for page, test in DELEGATED.items():
        if (ROOT / page).exists():
            assert page.split("/")[-1] in (ROOT / test).read_text(encoding="utf-8"), (page, test)
    covered = {p for p, _ in items()} | set(DELEGATED)
    assert {p for p in PAGES if fenced(p)} <= covered
    assert "README.md" in covered and len(items()) >= 10


def test_block_parsing():
    body = "# a comment\n$ syncsbc run a.yaml \\\n    --seed 1   # note\npython - <<'PY'   # card\nprint(1)\nPY\n"
    assert commands(body) == ["syncsbc run a.yaml --seed 1", "python - <<'PY'\nprint(1)\nPY"]
    assert shorten("syncsbc run a.yaml")[0] == "syncsbc run a.yaml --set duration_s=5"
    assert not_run("pip install -e . && syncsbc run x.yaml") == "syncsbc run x.yaml"
    assert not_run("python -m pytest -q -n 2") is None and shorten("echo hi") == ("echo hi", None)
