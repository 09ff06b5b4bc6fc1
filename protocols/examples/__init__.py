"""Worked example protocols (docs/tutorial.md): written against ``syncsbc.protocols.base`` alone."""
