"""``syncsbc check [NAME|module:Class] [--rules ours|authors|all]``: run the protocol conformance checks.

``--rules authors`` checks the authors' variant of a built-in stack (every authors' variant when no
NAME is given), ``--rules all`` both variants. Every check runs and reports on its own. Exit 0 when every check passes, 1 when one fails (its
shrunk counterexample is printed as replayable JSON: the robot's events and the whole schedule),
2 on a usage error (unknown protocol, bad option).
"""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.console import Console

from ..errors import UserError


def register(app: typer.Typer) -> None:
    @app.command("check")
    def check(
        protocol: str = typer.Argument(
            None, metavar="[NAME|module:Class]", help="Built-in stack name or module:Class; default: every built-in stack."
        ),
        examples: int = typer.Option(40, "--examples", "-n", help="Random schedules tried per check."),
        seed: int = typer.Option(0, "--seed", help="Seed of the search (same seed, same examples)."),
        classes: int = typer.Option(3, "--classes", help="Number of behavior classes M."),
        robots: int = typer.Option(3, "--robots", help="Robots driven by each schedule."),
        save: Path = typer.Option(None, "--save", help="Also write failing counterexamples as JSON into this folder."),
        fail_fast: bool = typer.Option(False, "--fail-fast", help="Stop at the first check that fails."),
        shrink: bool = typer.Option(True, "--shrink/--no-shrink", help="Shrink counterexamples (--no-shrink: faster, longer ones)."),
        rules: str = typer.Option("ours", "--rules", help="Variant of a built-in stack: ours, authors (the reference "
                                  "implementation's rules) or all (both)."),
    ) -> None:
        """Check a protocol: deterministic, isolated, well formed, sizes declared, its own invariants, the
        shipped components' specifications, agreement, and liveness under loss."""
        from syncsbc.protocols.registry import RULES, canonical_name, resolve, stacks_for
        from syncsbc.scenario.plugins import PluginError, resolve_protocol
        from syncsbc.testing.checks import check_protocol

        if examples < 1:
            raise UserError("must be at least 1", source="--examples")
        if classes < 2:
            raise UserError("must be at least 2", source="--classes")
        if robots < 2:
            raise UserError("must be at least 2", source="--robots")
        if rules not in (*RULES, "all"):
            raise UserError(f"must be one of {', '.join(RULES)}, all; got {rules!r}", source="--rules")
        rule_sets = list(RULES) if rules == "all" else [rules]
        targets = []
        for rule_set in rule_sets:
            names = [protocol] if protocol else list(stacks_for(rule_set))
            for name in names:
                if rule_set == "ours":
                    try:
                        targets.append((name, resolve_protocol(name)))
                    except PluginError as exc:
                        raise UserError(str(exc), source="protocol") from None
                    continue
                try:
                    targets.append((f"{canonical_name(name)} (rules {rule_set})", resolve(name, rule_set)))
                except LookupError as exc:
                    raise UserError(str(exc), source="--rules") from None
        if not targets:
            raise UserError(f"no built-in stack has a variant under rules {rules} yet", source="--rules")

        console = Console(highlight=False)
        valid = True
        for name, cls in targets:
            console.print(f"[bold]{name}[/] ({cls.__module__}:{cls.__qualname__}), {examples} examples, seed {seed}")
            with console.status(f"checking {name} ...") as status:
                report = check_protocol(
                    cls, n_classes=classes, examples=examples, seed=seed, n_robots=robots, fail_fast=fail_fast, shrink=shrink,
                    progress=lambda phase: status.update(f"checking {name}: {phase} ..."),
                )
            for r in report.results:
                mark = "[dim]--  [/]" if r.skipped else "[green]ok  [/]" if r.ok else "[red]FAIL[/]"
                detail = f"  [dim]({r.detail})[/]" if r.ok and r.detail else ""
                console.print(f"  {mark} {r.title}{detail}")
                if not r.ok:
                    console.print(f"       {r.detail}")
                    text = json.dumps(r.counterexample, indent=1)
                    console.print("       counterexample (save as a .json file; replay with "
                                  "[bold]python -m syncsbc.testing.replay FILE[/]):")
                    typer.echo(text)
                    if save is not None:
                        save.mkdir(parents=True, exist_ok=True)
                        path = save / f"{cls.__qualname__}-{r.name}.json"
                        path.write_text(text + "\n", encoding="utf-8")
                        console.print(f"       written to {path}")
            console.print("[green]valid[/]" if report.valid else "[red]invalid[/]")
            valid = valid and report.valid
        if not valid:
            # SystemExit, not typer.Exit: click's non-standalone mode (syncsbc.cli.main) turns an Exit
            # into a return value, which would end the process with status 0.
            raise SystemExit(1)
