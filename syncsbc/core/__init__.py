"""The ground floor: facts every layer shares (random streams, behavior classes, the known-controller
table, the shipped band-set names, geometry helpers, run-directory columns, the version). Imports nothing
else of the project (tests/test_layers.py)."""
