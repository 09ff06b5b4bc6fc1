# 8 HeRo+ robots running the known controller A2 (aggregation: robots gather into one compact group).
# Run it:  syncsbc run scenarios/examples/aggregation-a2.yaml
name: aggregation-a2
description: Known controller A2, 8 robots, 120 s, from the authors' grid placement.
seed: 0
duration_s: 120
arena:
  width_m: 1.71
  height_m: 1.42
robots:
  count: 8
  placement:
    kind: grid
    dx_m: 0.38
    dy_m: 0.7
behavior:
  schedule:
    - controller: A2
# Physics only: no classifier, protocol stack or radio (see scenarios/examples/esi-*.yaml for those).
protocol:
  stack: none
