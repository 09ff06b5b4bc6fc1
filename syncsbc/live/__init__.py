"""Live mode: the protocol stacks of a scenario run unchanged in real time, over UDP on loopback.

``run_live`` (:mod:`.session`) records the scenario once with the simulator (:mod:`.recording`:
positions and classifier output; no physics runs live), then runs every robot's stack in the same
``syncsbc.host.ProtocolHost`` as the simulator, on an asyncio real-time scheduler (:mod:`.clock`),
sending each message's datagram (:mod:`.codec`) on 127.0.0.0/8 (:mod:`.ports`) through the
simulator's loss, latency and partition models (:mod:`.radio`), one OS process per robot
(:mod:`.supervisor`, :mod:`.robot`) or one process for all (:mod:`.inprocess`). The robots' logs
(:mod:`.log`) are merged into a journal and belief log (:mod:`.merge`) and written as an ordinary run
directory (:mod:`.rundir`); :mod:`.compare` sets two run directories side by side and
:mod:`.invariants` checks the kit's invariants on what each robot handled.

Imports stay lazy: a robot process (``python -m syncsbc.live.robot``) loads this package and must not
pull in the simulator.
"""

__all__ = ["LiveOptions", "LiveRun", "run_live"]


def __getattr__(name: str):
    if name in __all__:
        from . import session

        return getattr(session, name)
    raise AttributeError(name)
