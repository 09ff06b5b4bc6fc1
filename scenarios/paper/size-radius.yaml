# Paper experiment: swarm size (5, 8, 16 robots; the classifier was trained on 8) x radio radius, ESB and
# ESI. The paper's point is network density ("increasing the number of robots increases network
# density"), so the arena stays the default 1.71 m x 1.42 m for every size, and each size is scored
# with convergence bands fitted at that size (builtin = 8 robots; docs/metrics.md). Each cell pools
# three behaviors x three random placements: 9 runs, as the paper's figure; under both rule sets.
name: size-radius
scenario: ../examples/aggregation-a1.yaml
set:
  classifier.model: builtin
  robots.placement: {kind: random}
  output.tof_stream: false
zip:
  robots.count: [5, 8, 16]
  metrics.bands: ["builtin:robots-5", builtin, "builtin:robots-16"]
grid:
  protocol.stack: [esb, esi]
  network.radius_m: [0.3, 0.8, 1.2]
  behavior.schedule.0.controller: [C1, A1, D1]
  protocol.rules: [ours, authors]
seeds: 3
metrics: [t_gt_s, sync.concluded, sync.delta_s, messages.sent]
