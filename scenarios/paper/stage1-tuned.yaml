# Paper experiment: Stage 1 as stage1.yaml, but each strategy with the parameters `syncsbc tune`
# found (as the paper tuned them with Optuna): scenarios/sweeps/tune-stage1.yaml, 40 trials per
# strategy (oracle classifier, A1/C1/D1 x 2 seeds, 90 s, early_weight 2, miss_penalty_s 10; 8.4 min
# with --workers 2 on the idle 2-core machine). Parameters copied from its best-STRATEGY.yaml files;
# bundled TCN here, as in stage1.yaml, and 10 seeds (the Stage-1 claim is judged on these runs).
# The tune's best objectives (s): sample_hold 22.88, averaging 27.30, entropy 15.65, variance 21.73,
# none with an early belief. Every on-threshold went to within
# 0.013 of the bottom of its search space (set by the off-threshold) and every hysteresis to 1: with the
# first prediction after t_GT nothing is ever early, so the objective only rewards believing sooner.
# The authors' four rules (protocol.rules: authors) at the parameters
# `syncsbc tune scenarios/sweeps/tune-stage1-authors.yaml --workers 2` found with the same budget (40
# trials x A1/C1/D1 x 2 seeds, oracle, 90 s; code f8bc7ad). Best objectives (s): sample_hold 22.51,
# averaging 12.08, entropy 20.70, variance 16.80 (variance early in 33% of its scored runs, the others
# never). Entropy's gate and averaging's ep again went to the bottom of their spaces.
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
    - {stack: sample_hold, belief: {hyst: 1, rho: 4.263542984296643, tau: 0.3434784191331657},
       trigger: {sigma: 0.05701089780753891}}
    - {stack: averaging, belief: {hyst: 1, on: 0.4190794792240708}}
    - {stack: entropy, belief: {hyst: 1, on: 0.3222517062507915}}
    - {stack: variance, belief: {hyst: 1, max_d: 0.49184995853974267, on: 0.3218958691252479}}
    - {stack: sample_hold, rules: authors, belief: {hyst: 1, rho: 5.581043399553268, tau: 0.3413370276846944},
       trigger: {sigma: 0.01215880494422723}}
    - {stack: averaging, rules: authors, belief: {ep: 0.05584364408728999, hyst: 1}}
    - {stack: entropy, rules: authors, belief: {bonus: 0.7894292777774912, gate: 0.30036529034350506}}
    - {stack: variance, rules: authors, belief: {eps: 0.14458575131465337, hyst: 16}}
  behavior.schedule.0.controller: [C1, A1, D1]
seeds: 10
metrics: [t_gt_s, sync.swarm_formation_delay_s, sync.false_positives, sync.concluded]
