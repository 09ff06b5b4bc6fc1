# 100 HeRo+ robots aggregating (A1) from a tight 10 x 10 grid in an arena scaled with the swarm, over a
# lossy radio that splits in two: robots 0-49 and 50-99 cannot hear each other from 15 s to 30 s; robot 7
# crashes at 20 s for 10 s. The oracle classifier on a short window (the swarm starts clumped, so it
# names aggregation after about 12 s) and ESB keep it quick: a run to look at with `syncsbc view`.
# Run it:  syncsbc run scenarios/examples/partition-100.yaml
name: partition-100
description: Known controller A1, 100 robots from a tight grid, 45 s, 15% loss, ESB, a partition from 15 s to 30 s, one crash.
seed: 0
duration_s: 45
arena:
  width_m: 1.71
  height_m: 1.42
  scale_with_robots: true
robots:
  count: 100
  placement:
    kind: grid
    dx_m: 0.2
    dy_m: 0.2
behavior:
  schedule:
    - controller: A1
classifier:
  model: oracle
  window: 100
  stride: 10
  oracle: {accuracy: 0.95, spread: 0.3}
protocol:
  stack: esb
network:
  radius_m: 0.8
  latency:
    model: exponential
    min_s: 0.005
    mean_s: 0.03
  loss:
    model: bernoulli
    p: 0.15
faults:
  partitions:
    - groups: [[0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40, 41, 42, 43, 44, 45, 46, 47, 48, 49]]
      direction: symmetric
      start_s: 15
      duration_s: 15
  crashes:
    - robot: 7
      at_s: 20
      restart_after_s: 10
      keep_state: true
