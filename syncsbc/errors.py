"""Errors a user can cause. The CLI prints them as one line and exits with code 2."""

from __future__ import annotations


class UserError(Exception):
    """A problem with the user's input: a bad scenario, a missing file, a wrong name.

    ``str(error)`` is the whole message, one line, naming the file and field where it can.
    """

    def __init__(self, message: str, *, source: str | None = None, field: str | None = None):
        self.source = source
        self.field = field
        parts = [p for p in (source, field) if p]
        prefix = ": ".join(parts)
        super().__init__(f"{prefix}: {message}" if prefix else message)


class RunFailure(Exception):
    """Work that could not finish for a reason outside the user's input (a lost cluster, say).

    The CLI prints it as one line and exits with code 1; ``--debug`` shows the traceback.
    """


class ProtocolCrash(RunFailure):
    """A protocol raised while handling an event in a run: which robot, when, on what, and the error.

    ``robot``; ``t_s`` the simulated (global) time and ``local_s`` the robot's local time, seconds;
    ``event`` the event being handled; ``error`` the exception it raised (also ``__cause__``).
    """

    def __init__(self, robot: int, t_s: float, local_s: float, event: object, error: BaseException):
        self.robot, self.t_s, self.local_s, self.event, self.error = robot, t_s, local_s, event, error
        what = type(event).__name__
        message = getattr(event, "message", None)
        if message is not None:
            what += f" ({getattr(message, 'kind', type(message).__name__)} from robot {getattr(message, 'sender', '?')})"
        elif getattr(event, "name", None) is not None:
            what += f" ({event.name})"
        reason = " ".join(str(error).split()) or type(error).__name__
        super().__init__(f"robot {robot}'s protocol raised {type(error).__name__} at t={t_s:.6g} s "
                         f"(local {local_s:.6g} s) handling {what}: {reason} (--debug shows the traceback)")


class MissingExtra(UserError):
    """A feature whose optional dependencies are not installed; the message names the extra to install."""

    def __init__(self, feature: str, extra: str, *, source: str | None = None):
        self.extra = extra
        super().__init__(f"{feature} needs the optional dependencies of syncsbc[{extra}]: "
                         f"pip install 'syncsbc[{extra}]'", source=source)


def require_extra(module: str, extra: str, feature: str, *, source: str | None = None) -> None:
    """Import ``module`` (to check it is installed), or raise MissingExtra naming ``extra``."""
    import importlib

    try:
        importlib.import_module(module)
    except ImportError:
        raise MissingExtra(feature, extra, source=source) from None
