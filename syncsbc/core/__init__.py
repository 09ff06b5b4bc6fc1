"""The ground floor: facts every layer shares (random streams, behavior classes, the known-controller
table, geometry helpers, run-directory columns). Imports nothing else of the project."""
