# Anomaly scenario 2 (paper, Sec. anomaly detection): 8 robots run cyclic pursuit (C1) while robots 0
# and 5 run the aggregation controller A1. Each robot synchronizes its belief with ESB; the two robots
# on the other controller should see their own anomaly likelihood rise over time.
# Run it:  syncsbc run scenarios/paper/anomaly-controller.yaml   (beliefs.csv: anomaly column per robot)
name: anomaly-controller
description: C1, 8 robots, robots 0 and 5 on A1, bundled TCN, ESB, 0.8 m radius, 120 s.
seed: 0
duration_s: 120
robots:
  count: 8
  placement: {kind: grid, dx_m: 0.38, dy_m: 0.7}
behavior:
  schedule:
    - controller: C1
  overrides:
    - {robots: [0, 5], controller: A1}
classifier:
  model: builtin
protocol:
  stack: esb
network:
  radius_m: 0.8
output:
  tof_stream: false
