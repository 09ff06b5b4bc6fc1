"""Output places checked before any work: a folder that can be created and written, a file that can be written.

Each check probes for real (it creates the missing folders and a temporary file, then removes the file),
so a read-only file system, a missing permission or a path through an existing file is a one-line
:class:`~syncsbc.errors.UserError` naming the path before a second of simulation or rendering.
"""

from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path

from ..errors import UserError


def _reason(exc: OSError) -> str:
    if exc.errno in (errno.EACCES, errno.EPERM):
        return "permission denied"
    if exc.errno == errno.EROFS:
        return "read-only file system"
    if exc.errno in (errno.ENOTDIR, errno.EEXIST):
        return "a part of the path is a file, not a directory"
    if exc.errno == errno.ENAMETOOLONG:
        return "name too long"
    if exc.errno == errno.ENOSPC:
        return "no space left on the device"
    return exc.strerror or type(exc).__name__


def ensure_writable_dir(path: Path, what: str = "output directory") -> None:
    """Create ``path`` (and its parents) if missing and prove a file can be written in it."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UserError(f"{what} exists and is not a directory", source=str(path))
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".syncsbc-probe-", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise UserError(f"cannot write the {what}: {_reason(exc)}", source=str(path)) from None


def ensure_writable_file(path: Path, what: str = "output file") -> None:
    """``path`` can be written: not a directory, its folder creatable and writable, itself writable if it exists."""
    path = Path(path)
    if path.is_dir():
        raise UserError(f"is a directory; the {what} is a file", source=str(path))
    ensure_writable_dir(path.parent if str(path.parent) else Path("."), f"folder of the {what}")
    if path.exists() and not os.access(path, os.W_OK):
        raise UserError(f"cannot write the {what}: permission denied", source=str(path))
