# Closed-loop behavior switching (paper, Sec. behavior switching): 8 robots start in cyclic pursuit
# (C1); each robot switches itself to aggregation (A1) when its own synchronized belief says cyclic
# pursuit, and to dispersal (D1) when it says aggregation. No robot is told when to switch.
# Delta per switch = spread of the robots' switch times (summary.json `switches`, per step).
# Run it:  syncsbc run scenarios/paper/base/switching.yaml --set protocol.stack=esb
name: switching
description: C1 -> A1 -> D1 on each robot's own synchronized belief, 8 robots, bundled TCN, ESI, 240 s.
seed: 0
duration_s: 240
robots:
  count: 8
  placement: {kind: grid, dx_m: 0.38, dy_m: 0.7}
behavior:
  schedule:
    - {controller: C1, until: {on_sync: own}}
    - {controller: A1, until: {on_sync: own}}
    - {controller: D1}
classifier:
  model: builtin
protocol:
  stack: esi
network:
  radius_m: 0.8
output:
  tof_stream: false
