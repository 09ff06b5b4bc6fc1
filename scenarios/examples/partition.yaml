# 8 HeRo+ robots in cyclic pursuit (C1) whose network splits and heals: the left half and the right half
# cannot hear each other from 20 s to 50 s; then robot 3 can send but not hear from 60 s to 80 s; robot 6
# crashes at 30 s and reboots with its state at 45 s; robot 2's radio is off from 90 s to 100 s; clocks
# are slightly off.
# Run it:  syncsbc run scenarios/examples/partition.yaml
name: partition
description: Known controller C1, 8 robots, 120 s, with a partition, a one-way cut, a crash and a blackout.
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
    - controller: C1
network:
  radius_m: 0.8
  latency:
    model: exponential
    min_s: 0.005
    mean_s: 0.03
  loss:
    model: bernoulli
    p: 0.05
faults:
  partitions:
    - groups: [[0, 1, 4, 5], [2, 3, 6, 7]]
      direction: symmetric
      start_s: 20
      duration_s: 30
    - groups: [[0, 1, 2, 4, 5, 6, 7]]   # everyone but robot 3 comes first: nobody's messages reach 3
      direction: one_way
      start_s: 60
      duration_s: 20
  crashes:
    - robot: 6
      at_s: 30
      restart_after_s: 15
      keep_state: true
  blackouts:
    - robots: [2]
      start_s: 90
      duration_s: 10
  clocks:
    offset_std_s: 0.05
    drift_std_ppm: 30
