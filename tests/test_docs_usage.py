"""Usage summaries in docs (```text blocks that open with ``syncsbc COMMAND``) name exactly the command's options.

A summary is not run (it is syntax, not a command); instead its options are compared with the ones the
command declares, so an option added, renamed or removed in the code shows up here until the page follows.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import typer

from syncsbc.cli import app

ROOT = Path(__file__).resolve().parents[1]
BLOCK = re.compile(r"^```text[^\n]*\n(syncsbc ([a-z-]+) .*?)^```", re.M | re.S)
OPTION = re.compile(r"(?<![\w-])(--[a-z][\w-]*)")


def summaries() -> list[tuple[str, str, str]]:
    """(page, command, summary text) of every usage summary in README.md and docs/*.md."""
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    return [(p.relative_to(ROOT).as_posix(), m[2], m[1]) for p in pages for m in BLOCK.finditer(p.read_text("utf-8"))]


def declared(command: str) -> set[str]:
    """Every long option of ``syncsbc COMMAND`` (both halves of an --x/--no-x flag), --help excluded."""
    group = typer.main.get_command(app)
    cmd = group.commands[command]  # type: ignore[attr-defined]
    names = {opt for param in cmd.params for opt in (*param.opts, *param.secondary_opts) if opt.startswith("--")}
    return names - {"--help"}


@pytest.mark.parametrize(("page", "command", "text"), summaries(), ids=[f"{p}:{c}" for p, c, _ in summaries()])
def test_usage_summary_names_every_option(page, command, text):
    shown = set(OPTION.findall(text))
    options = declared(command)
    assert shown - options == set(), f"{page}: `syncsbc {command}` has no option {sorted(shown - options)}"
    missing = {o for o in options - shown if not (o.startswith("--no-") and "--" + o[5:] in shown)}
    assert missing == set(), f"{page}: the usage summary of `syncsbc {command}` lacks {sorted(missing)}"


def test_summaries_found():
    assert {c for _, c, _ in summaries()} >= {"calibrate", "reproduce", "sweep", "tune"}
