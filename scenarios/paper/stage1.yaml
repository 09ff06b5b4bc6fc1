# Paper experiment: Stage 1, belief-formation delay against t_GT for the four internal-belief strategies
# x three behaviors x ten initial conditions (random placements: seeds 0-9) x both rule sets (ours and
# the authors' code rule for rule; docs/protocols.md). Bundled TCN.
# Delay per robot d_i = t_i^b - t_GT (sync.formation_delay_s); reproduce scores the mean |d_i|.
name: stage1
scenario: ../examples/aggregation-a1.yaml
set:
  classifier.model: builtin
  network.radius_m: 0.8
  robots.placement: {kind: random}
  output.tof_stream: false
grid:
  protocol.stack: [sample_hold, averaging, entropy, variance]
  behavior.schedule.0.controller: [C1, A1, D1]
  protocol.rules: [ours, authors]
seeds: 10
metrics: [t_gt_s, sync.swarm_formation_delay_s, sync.false_positives, sync.concluded]
