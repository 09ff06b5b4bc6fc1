"""The ``syncsbc`` command line: parse, call the API, print. Commands live in ``syncsbc.commands``.

Errors the user can cause (``UserError``) print one red line and exit with code 2; ``--debug``
shows the traceback instead.
"""

from __future__ import annotations

import importlib
import sys

import typer
from rich.console import Console
from rich.markup import escape

from .errors import RunFailure, UserError

app = typer.Typer(
    name="syncsbc",
    help="Decentralized swarm behavior classification and synchronized consensus, simulated.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

#: Modules of syncsbc.commands; each defines ``register(app)``. Heavy imports stay inside the commands.
COMMAND_MODULES = ("run", "scenario", "calibrate", "plot", "render", "view", "learn", "check", "sweep", "tune", "reproduce", "results", "live", "compare")

_state = {"debug": False}


def _print_version(value: bool) -> None:
    if value:
        from . import __version__

        typer.echo(f"syncsbc {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(
    debug: bool = typer.Option(False, "--debug", help="Show tracebacks for user errors."),
    version: bool = typer.Option(False, "--version", is_eager=True, callback=_print_version, help="Print the version and exit."),
) -> None:
    _state["debug"] = debug


for _name in COMMAND_MODULES:
    importlib.import_module(f"syncsbc.commands.{_name}").register(app)


def _click_exceptions() -> tuple[type, ...]:
    """ClickException classes: click's own and the copy recent typer releases vendor."""
    found = []
    for module in ("click.exceptions", "typer._click.exceptions"):
        try:
            found.append(importlib.import_module(module).ClickException)
        except (ImportError, AttributeError):
            continue
    return tuple(found)


def main(argv: list[str] | None = None) -> None:
    """Entry point of the console script and ``python -m syncsbc``."""
    args = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in args
    err = Console(stderr=True)
    try:
        # Outside standalone mode click returns a command's typer.Exit code instead of raising it.
        code = app(args=args, prog_name="syncsbc", standalone_mode=False)
    except UserError as exc:
        if debug:
            raise
        err.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False, soft_wrap=True)
        sys.exit(2)
    except RunFailure as exc:
        if debug:
            raise
        err.print(f"[bold red]failed:[/] {escape(str(exc))}", highlight=False, soft_wrap=True)
        sys.exit(1)
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except typer.Abort:
        err.print("aborted")
        sys.exit(130)
    except Exception as exc:  # click usage errors (bad option, unknown command) carry their own exit code (2)
        if isinstance(exc, _click_exceptions()):
            exc.show()
            sys.exit(exc.exit_code)
        raise
    sys.exit(code if isinstance(code, int) else 0)
