# Tune the four Stage-1 belief rules: each robot's first correct internal belief should come at t_GT,
# not before (early beliefs cost early_weight per second), scored on three behaviors x 2 seeds.
# Run it:  syncsbc tune scenarios/sweeps/tune-stage1.yaml --workers 2
# Then:    include: [../../runs/tune/tune-stage1/best-sample_hold.yaml] in a scenario
name: tune-stage1
scenario: ../examples/aggregation-a1.yaml
set:
  classifier.model: oracle
  duration_s: 90
grid:
  behavior.schedule.0.controller: [A1, C1, D1]
seeds: 2
strategies: [sample_hold, averaging, entropy, variance]
trials: 40
early_weight: 2.0
miss_penalty_s: 10.0
