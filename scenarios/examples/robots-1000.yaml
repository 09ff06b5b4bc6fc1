# 1000 HeRo+ robots aggregating (A1) in an arena scaled to keep the 8-robot density (19.1 m x 15.9 m), at
# random positions, each hearing about 6 others within 0.8 m over a mildly lossy radio.
# Run it:  syncsbc run scenarios/examples/robots-1000.yaml
name: robots-1000
description: Known controller A1, 1000 robots, 60 s, arena scaled with the swarm, 10% loss.
seed: 0
duration_s: 60
arena:
  width_m: 1.71
  height_m: 1.42
  scale_with_robots: true
robots:
  count: 1000
  placement:
    kind: random
behavior:
  schedule:
    - controller: A1
network:
  radius_m: 0.8
  latency:
    model: exponential
    min_s: 0.002
    mean_s: 0.05
  loss:
    model: bernoulli
    p: 0.1
# The oracle classifier keeps this example near real time; with the bundled TCN (classifier.model:
# builtin) 1000 robots classify ~735 windows per simulated second once their windows fill (27 s).
classifier:
  model: oracle
