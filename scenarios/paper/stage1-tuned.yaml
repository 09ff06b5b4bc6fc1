# Paper experiment: Stage 1 as stage1.yaml, but each strategy with the parameters `syncsbc tune`
# found (as the paper tuned them with Optuna): scenarios/sweeps/tune-stage1.yaml, 12 trials per
# strategy (oracle classifier, A1/C1/D1 x 2 seeds, 90 s, early_weight 2, miss_penalty_s 10).
# Parameters copied from its best-STRATEGY.yaml files; bundled TCN here, as in stage1.yaml. The tune's
# best objectives (s): sample_hold 26.78, averaging 28.85, entropy 17.17, variance 22.93.
# Run it:  syncsbc reproduce stage1-tuned   (or: syncsbc sweep scenarios/paper/stage1-tuned.yaml)
name: stage1-tuned
scenario: ../examples/aggregation-a1.yaml
set:
  classifier.model: builtin
  network.radius_m: 0.8
  robots.placement: {kind: random}
  output.tof_stream: false
grid:
  protocol:
    - {hyst: 2, rho: 6.399210213275238, sigma: 0.0944668917049584, stack: sample_hold, tau: 0.4121473997800493}
    - {avg_on: 0.44835947142685895, hyst: 1, stack: averaging}
    - {entropy_on: 0.3554630772466476, hyst: 1, stack: entropy}
    - {hyst: 1, stack: variance, variance_max: 0.23915229407377053, variance_on: 0.35392590074544783}
  behavior.schedule.0.controller: [C1, A1, D1]
seeds: 3
metrics: [t_gt_s, sync.swarm_formation_delay_s, sync.false_positives, sync.concluded]
