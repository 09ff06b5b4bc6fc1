"""Pure per-robot protocol stacks (numpy and the standard library only; installed as syncsbc.protocols).

Public API: ``make_stack``, the stacks ``PureSH``, ``ESB``, ``ESI`` and the Stage-1 stacks
``SampleHold``, ``Averaging``, ``EntropyFusion``, ``NeighbourVariance``; the interface in ``base``.
"""

from .base import (
    Action,
    Broadcast,
    CancelTimer,
    Event,
    InternalBeliefChanged,
    Message,
    MessageReceived,
    PredictionReady,
    Protocol,
    ProtocolView,
    SetTimer,
    Started,
    SyncBeliefChanged,
    TimerFired,
)
from .registry import DEFAULT_STACK, STACKS, make_stack, resolve
from .params import Params
from .stack import STEP, ConsensusParams, Stack
from .stacks import ESB, ESI, GOSSIP_MERGE, GOSSIP_QUIET, GOSSIP_ROLL, IBS_FORWARD, IBS_QUIET, PureSH
from .stage1 import Averaging, EntropyFusion, NeighbourVariance, SampleHold

__all__ = [
    "Action", "Broadcast", "CancelTimer", "Event", "InternalBeliefChanged", "Message", "MessageReceived",
    "PredictionReady", "Protocol", "ProtocolView", "SetTimer", "Started", "SyncBeliefChanged", "TimerFired",
    "DEFAULT_STACK", "STACKS", "make_stack", "resolve", "STEP", "Stack", "Params", "ConsensusParams",
    "ESB", "ESI", "PureSH", "GOSSIP_MERGE", "GOSSIP_QUIET", "GOSSIP_ROLL", "IBS_FORWARD", "IBS_QUIET",
    "Averaging", "EntropyFusion", "NeighbourVariance", "SampleHold",
]
