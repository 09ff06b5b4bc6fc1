# The whole SyncSBC pipeline: 8 HeRo+ robots aggregate (A1); each classifies the swarm's behavior
# from its own ToF stream with the bundled TCN, smooths it, forms an internal belief by
# Sample-and-Hold and synchronizes it with the Integrated Belief Synchronizer over a 0.8 m radio,
# sending only when its event trigger fires (ESI).
# Run it:  syncsbc run scenarios/examples/syncsbc-esi.yaml
name: syncsbc-esi
description: Known controller A1, 8 robots, 120 s, bundled TCN, ESI stack, 0.8 m radius.
seed: 0
duration_s: 120
robots:
  count: 8
  placement: {kind: grid, dx_m: 0.38, dy_m: 0.7}
behavior:
  schedule:
    - controller: A1
classifier:
  model: builtin
protocol:
  stack: esi
network:
  radius_m: 0.8
