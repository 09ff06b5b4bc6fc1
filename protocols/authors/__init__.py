"""The authors' rule set: stacks that follow the reference implementation rule for rule, quirks included.

Selected in a scenario with ``protocol.rules: authors`` (the default, ``ours``, is ``syncsbc.protocols.STACKS``).
``AUTHORS_STACKS`` maps the same canonical stack names as ``STACKS`` to the authors' variants; every
difference from our default rules is listed in docs/protocols.md ("Differences from the authors' code").
"""

from __future__ import annotations

from ..base import Protocol
from .stage1 import STAGE1_STACKS
from .esb import AuthorsESB
from .esi import AuthorsESI

#: The authors' variant of each built-in stack, by the same canonical name as ``STACKS``.
AUTHORS_STACKS: dict[str, type[Protocol]] = {}
AUTHORS_STACKS.update(STAGE1_STACKS)  # sample_hold, pure_sh, averaging, entropy, variance
AUTHORS_STACKS["esb"] = AuthorsESB
AUTHORS_STACKS["esi"] = AuthorsESI
