# Beyond the paper: 100 robots, arena scaled to keep 8 robots' area per robot, random placement,
# ESB and ESI on dispersal, 180 s, oracle classifier (the TCN is too slow at this size on a laptop;
# aggregation of 100 robots had not reached its bands (no t_GT) after 90 s).
name: beyond-100
scenario: ../examples/dispersal-d1.yaml
set:
  classifier.model: oracle
  duration_s: 180
  robots.count: 100
  arena.scale_with_robots: true
  robots.placement: {kind: random}
  network.radius_m: 0.8
  output.tof_stream: false
grid:
  protocol.stack: [esb, esi]
seeds: 1
metrics: [t_gt_s, sync.concluded, sync.delta_s, messages.sent]
