"""The swarm behavior classes, in the one order used everywhere.

Index k of a class-probability vector (classifier output, belief, confusion-matrix row) is ``CLASSES[k]``;
``Behavior`` is the same set as a type, for scenario fields and annotations.
"""

from __future__ import annotations

from typing import Literal, get_args

Behavior = Literal["aggregation", "cyclic_pursuit", "dispersal"]

#: Class order: index k of a probability vector is CLASSES[k].
CLASSES: tuple[str, ...] = get_args(Behavior)
