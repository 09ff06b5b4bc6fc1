# Paper experiment: swarm size (5, 8, 16 robots; the classifier was trained on 8) x radio radius, ESI on
# aggregation, arena scaled to keep 8 robots' area per robot, random placement: 9 runs per seed.
name: size-radius
scenario: ../examples/aggregation-a1.yaml
set:
  classifier.model: builtin
  protocol.stack: esi
  arena.scale_with_robots: true
  robots.placement: {kind: random}
  output.tof_stream: false
grid:
  robots.count: [5, 8, 16]
  network.radius_m: [0.5, 0.8, 1.2]
seeds: 1
metrics: [t_gt_s, sync.concluded, sync.delta_s, messages.sent]
