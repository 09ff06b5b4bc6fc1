# Beyond the paper: 100 robots, arena scaled to keep 8 robots' area per robot, random placement,
# ESB and ESI on dispersal, 300 s, oracle classifier (the TCN is too slow at this size on a laptop;
# aggregation of 100 robots had not reached its bands (no t_GT) after 90 s).
# Bands fitted on 100-robot runs (docs/metrics.md "Bands for 100 and 1000 robots"): a 100-robot
# dispersal never puts every robot at a wall, so the 8-robot dispersal band is never entered. With
# them t_GT is 128 s; the oracle names the behavior from t_GT + 5 s, and ESI's lane grows by about one
# robot a second (claims are serialized), so its last robot concludes about 110 s later: 180 s left
# 76 of 100 robots unconcluded, 300 s does not.
name: beyond-100
scenario: ../examples/dispersal-d1.yaml
set:
  classifier.model: oracle
  duration_s: 300
  robots.count: 100
  arena.scale_with_robots: true
  robots.placement: {kind: random}
  network.radius_m: 0.8
  output.tof_stream: false
  metrics.bands: "builtin:robots-100"
grid:
  protocol.stack: [esb, esi]
  protocol.rules: [ours, authors]
seeds: 1
metrics: [t_gt_s, sync.concluded, sync.delta_s, messages.sent]
