"""Names of the shipped convergence-band sets, as a scenario's ``metrics.bands`` gives them.

``builtin`` is the default set (``syncsbc/measure/default_bands.json``, fitted on 8 robots);
``builtin:NAME`` is one of :data:`SHIPPED_BANDS` (``syncsbc/measure/bands/NAME.json``).
tests/test_core.py checks that these names and the shipped files agree.
"""

from __future__ import annotations

BUILTIN = "builtin"

#: The other shipped sets (``builtin:NAME``), sorted by name.
SHIPPED_BANDS: tuple[str, ...] = ("robots-100", "robots-1000", "robots-10000", "robots-16", "robots-5")

#: The files, relative to the ``syncsbc.measure`` package.
DEFAULT_BANDS_FILE = "default_bands.json"
BANDS_FOLDER = "bands"


def shipped_name(spec: str) -> str | None:
    """NAME of a ``builtin:NAME`` spec (None for anything else, shipped or not)."""
    prefix = BUILTIN + ":"
    return str(spec)[len(prefix):] if str(spec).startswith(prefix) else None


def unknown_named_bands(spec: str) -> str | None:
    """Why ``spec`` of the form ``builtin:NAME`` names no shipped set (None when it does, or is not of
    that form)."""
    name = shipped_name(spec)
    if name is None or name in SHIPPED_BANDS:
        return None
    return f"no shipped bands named {name!r} (shipped: {', '.join(SHIPPED_BANDS)})"
