"""``syncsbc live SCENARIO``: the scenario's protocol stacks in real time over UDP on loopback."""

from __future__ import annotations

import shutil
from pathlib import Path

import typer


def register(app: typer.Typer) -> None:
    @app.command("live")
    def live(
        file: Path = typer.Argument(..., help="Scenario file."),
        robots: int = typer.Option(None, "--robots", help="Number of robots (overrides robots.count)."),
        port_base: int = typer.Option(0, "--port-base", help="Robot i listens on UDP port P+i (default 0: ports the system picks)."),
        duration: float = typer.Option(None, "--duration", help="Run length, seconds (overrides duration_s)."),
        out: Path = typer.Option(None, "--out", "-o", help="Run directory (default: runs/NAME-sSEED-TIME-live)."),
        mode: str = typer.Option("processes", "--mode", help="'processes' (one OS process per robot) or 'asyncio' (one process, all robots)."),
        address: str = typer.Option("127.0.0.1", "--address", help="Loopback address to bind (127.0.0.0/8 only)."),
        time_scale: float = typer.Option(1.0, "--time-scale", help="Run k times faster than real time (timers and replay)."),
        neighbours: str = typer.Option("trace", "--neighbours", help="'trace' (the recorded motion, replayed) or 'placement' (fixed graph)."),
        recording: Path = typer.Option(None, "--recording", help="Replay this recording (a live run's recorded/) instead of simulating first."),
        set_: list[str] = typer.Option([], "--set", help="Override key.path=value (repeatable)."),
        check: bool = typer.Option(True, "--check/--no-check", help="Replay each robot's events through the conformance kit's checks (live.json)."),
        force: bool = typer.Option(False, "--force", help="Reuse a non-empty --out."),
        as_json: bool = typer.Option(False, "--json", help="Print summary.json to stdout instead of a table."),
    ) -> None:
        """Record the scenario once with the simulator (OUT/recorded), then run every robot's stack live for
        the duration and write OUT as a run directory (plot, view and compare read it)."""
        from rich.console import Console

        from ..live import LiveOptions, run_live
        from ..scenario import load_scenario
        from .outdir import prepare_run_dir
        from .run import default_run_dir, summary_table

        overrides = list(set_)
        if robots is not None:
            overrides.append(f"robots.count={robots}")
        if duration is not None:
            overrides.append(f"duration_s={duration}")
        scenario = load_scenario(file, overrides=overrides)
        out_dir = out if out is not None else Path(f"{default_run_dir(scenario.name, scenario.seed)}-live")
        prepare_run_dir(out_dir, force)
        if force:
            for sub in ("live", "recorded") if recording is None else ("live",):
                if (out_dir / sub).is_dir():
                    shutil.rmtree(out_dir / sub)
        options = LiveOptions(mode=mode, address=address, port_base=port_base, time_scale=time_scale,
                              neighbours=neighbours, recording=recording, check=check)
        err = Console(stderr=True)
        if not as_json:
            err.print(f"live: {scenario.robots.count} robots ({mode}), {scenario.duration_s:g} s at {time_scale:g}x real time")
        result = run_live(scenario, out_dir, options, search_dirs=(str(Path(file).parent),))
        if as_json:
            typer.echo((result.path / "summary.json").read_text(encoding="utf-8"), nl=False)
        else:
            from ..measure.summary import Summary
            import json

            summary = Summary.from_json(json.loads((result.path / "summary.json").read_text(encoding="utf-8")))
            Console().print(summary_table(summary, result.path))
            inv = result.live.get("invariants")
            if inv is not None:
                verdict = "no violation" if not inv["violations"] else f"{len(inv['violations'])} violation(s)"
                Console().print(f"kit checks on {inv['events']} events: {verdict}")
                for v in inv["violations"]:
                    Console().print(f"  {v}", highlight=False)
        if result.live.get("invariants", {}).get("violations"):
            raise typer.Exit(1)
