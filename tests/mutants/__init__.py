"""Seeded bugs in copies of the built-in protocols: the conformance kit must catch every one.

Each mutant is a subclass of a built-in stack (or of one of its components) with one bug a protocol
author could plausibly make. ``CATCHES`` names the checks allowed to catch it (the one that exists
for the bug first). ``CORPUS`` lists them all; ``tests/test_mutants.py`` runs ``syncsbc check``'s
code path on each, and ``benchmarks/bench_mutants.py`` prints the kill ratio.
"""

from . import esb, esi, generic, stage1

CORPUS = tuple(
    cls for module in (esb, esi, stage1, generic) for cls in vars(module).values()
    if isinstance(cls, type) and getattr(cls, "CATCHES", None) and cls.__module__ == module.__name__
)
