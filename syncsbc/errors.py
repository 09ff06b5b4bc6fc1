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
