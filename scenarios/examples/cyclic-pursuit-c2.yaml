# 8 HeRo+ robots running the known controller C2 (cyclic pursuit: robots circle the swarm centroid).
# Run it:  syncsbc run scenarios/examples/cyclic-pursuit-c2.yaml
name: cyclic-pursuit-c2
description: Known controller C2, 8 robots, 120 s, from the authors' grid placement.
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
    - controller: C2
# Physics only: no classifier, protocol stack or radio (see scenarios/examples/esi-*.yaml for those).
protocol:
  stack: none
