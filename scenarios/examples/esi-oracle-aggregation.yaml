# 8 robots aggregating (A1) and agreeing on it: the oracle classifier (a noisy softmax around the
# true behavior once the swarm shows it) feeds the esi protocol stack over a 0.8 m radio.
# Run it:  syncsbc run scenarios/examples/esi-oracle-aggregation.yaml
name: esi-oracle-aggregation
description: Known controller A1, 8 robots, 120 s, oracle classifier, esi stack, 0.8 m radius.
seed: 0
duration_s: 120
robots:
  count: 8
  placement: {kind: grid, dx_m: 0.38, dy_m: 0.7}
behavior:
  schedule:
    - controller: A1
classifier:
  model: oracle
  oracle: {accuracy: 0.95, spread: 0.3}
protocol:
  stack: esi
network:
  radius_m: 0.8
