"""The package version, declared once: pyproject.toml reads it from here, ``syncsbc.__version__`` is it."""

__version__ = "0.1.0"
