# Tune the authors' four Stage-1 belief rules (protocol.rules: authors) as tune-stage1.yaml tunes ours:
# each robot's first correct internal belief should come at t_GT, not before, scored on three behaviors
# x 2 seeds and 40 trials per rule, the budget tune-stage1.yaml gives ours (960 runs of about 0.4 s CPU
# each: about 6 minutes with --workers 2 on the 2-core machine). The search spaces are the authors' own parameters (docs/protocols.md "Differences
# from the authors' code"): S&H's tau, rho, hysteresis and sigma as ours; averaging's count-up mean ep
# and hysteresis; entropy fusion's gate on the own P and the neighbour bonus; neighbour variance's
# count-up disagreement eps and hysteresis.
# Run it:  syncsbc tune scenarios/sweeps/tune-stage1-authors.yaml --workers 2
name: tune-stage1-authors
scenario: ../examples/aggregation-a1.yaml
set:
  classifier.model: oracle
  duration_s: 90
  protocol.rules: authors
grid:
  behavior.schedule.0.controller: [A1, C1, D1]
seeds: 2
strategies: [sample_hold, averaging, entropy, variance]
trials: 40
early_weight: 2.0
miss_penalty_s: 10.0
space:
  sample_hold: {belief.tau: [0.34, 0.95], belief.rho: [0.0, 10.0], belief.hyst: [1, 10], trigger.sigma: [0.0, 0.1]}
  averaging: {belief.ep: [0.05, 0.95], belief.hyst: [1, 10]}
  entropy: {belief.gate: [0.3, 0.95], belief.bonus: [0.0, 1.0]}
  variance: {belief.eps: [0.001, 0.15], belief.hyst: [1, 40]}
