# Beyond the paper: 1000 robots, arena scaled to keep 8 robots' area per robot (19.1 m x 15.9 m),
# random placement, ESB and ESI on dispersal (D1), one seed, oracle classifier (the bundled TCN costs
# about 10 ms per window on a CPU: 1000 robots x 0.73 windows/s would dominate the run).
# Dispersal of 1000 robots is slow: robots reach the walls over minutes (the fraction at a wall is
# 0.17 at 100 s, 0.24 at 500 s, 0.27 at 1500 s), so t_GT under bands fitted on 1000-robot runs is about
# 450 s and the run lasts 520 s (docs/metrics.md "Bands for 100 and 1000 robots").
name: beyond-1000
scenario: ../examples/dispersal-d1.yaml
set:
  classifier.model: oracle
  duration_s: 520
  robots.count: 1000
  arena.scale_with_robots: true
  robots.placement: {kind: random}
  network.radius_m: 0.8
  output.tof_stream: false
  output.robots_rate_hz: 1
  metrics.bands: "builtin:robots-1000"
grid:
  protocol.stack: [esb, esi]
  protocol.rules: [ours, authors]
seeds: 1
metrics: [t_gt_s, sync.concluded, sync.delta_s, messages.sent]
