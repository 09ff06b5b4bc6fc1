# Anomaly scenario 1 (paper, Sec. anomaly detection): 8 robots disperse (D1) while robot 3 is halted
# from the start. Every robot classifies from its own ToF stream and synchronizes with ESB; the halted
# robot's own evidence disagrees with its neighbours', so its anomaly likelihood should rise.
# Run it:  syncsbc run scenarios/paper/anomaly-halted.yaml   (beliefs.csv: anomaly column per robot)
name: anomaly-halted
description: D1, 8 robots, robot 3 halted, bundled TCN, ESB, 0.8 m radius, 120 s.
seed: 0
duration_s: 120
robots:
  count: 8
  placement: {kind: grid, dx_m: 0.38, dy_m: 0.7}
behavior:
  schedule:
    - controller: D1
  overrides:
    - {robots: [3], halted: true}
classifier:
  model: builtin
protocol:
  stack: esb
network:
  radius_m: 0.8
output:
  tof_stream: false
