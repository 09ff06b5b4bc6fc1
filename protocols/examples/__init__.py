"""Worked example protocols: ``majority`` (docs/tutorial.md) is written against ``syncsbc.protocols.base``
alone; ``esb_entropy`` builds on a built-in stack through its extension points (docs/protocols.md)."""
