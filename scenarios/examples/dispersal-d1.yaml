# 8 HeRo+ robots running the known controller D1 (dispersal: robots spread out to cover the arena).
# Run it:  syncsbc run scenarios/examples/dispersal-d1.yaml
name: dispersal-d1
description: Known controller D1, 8 robots, 120 s, from the authors' grid placement.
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
    - controller: D1
# Physics only: no classifier, protocol stack or radio (see scenarios/examples/esi-*.yaml for those).
protocol:
  stack: none
