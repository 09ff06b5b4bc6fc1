# 10,000 HeRo+ robots dispersing (D1) in an arena scaled to keep the 8-robot density (60.5 m x 50.2 m), at
# random positions: physics and sensing only, with ground truth from the bands fitted at this size.
# Run it:  syncsbc run scenarios/examples/robots-10000.yaml
name: robots-10000
description: Known controller D1, 10,000 robots, 60 s, arena scaled with the swarm, physics only.
seed: 0
duration_s: 60
arena:
  width_m: 1.71
  height_m: 1.42
  scale_with_robots: true
robots:
  count: 10000
  placement:
    kind: random
behavior:
  schedule:
    - controller: D1
# Physics only: no classifier, protocol stack or radio.
protocol:
  stack: none
metrics:
  # Fitted on two 10,000-robot D1 runs (docs/metrics.md); only dispersal has bands at this size.
  bands: builtin:robots-10000
output:
  # One robot row a second and no ToF streams keep the run directory small (~30 MB of robot rows).
  robots_rate_hz: 1
  tof_stream: false
