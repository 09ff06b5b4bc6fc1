"""The pipeline: a scenario's run assembled above the kernel.

``syncsbc.pipeline.simulation`` holds the public ``simulate()`` and ``Simulation``; ``build`` makes the
on-board part (classifier, protocol stacks, fault timeline, radio medium) and wires it to the kernel;
``onboard`` runs it during the simulation; ``results`` adds its files and summary blocks to the result.
Imports of this package stay lazy: ``import syncsbc`` must not pull in the simulator.
"""
