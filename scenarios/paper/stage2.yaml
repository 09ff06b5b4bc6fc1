# Paper experiment: Stage 2, sync delay Delta and message counts of PureSH, ESB and ESI x three
# behaviors x both rule sets (ours, the authors'), authors' grid placement, 0.8 m radius, bundled TCN,
# 10 seeds.
name: stage2
scenario: ../examples/aggregation-a1.yaml
set:
  classifier.model: builtin
  network.radius_m: 0.8
  output.tof_stream: false
grid:
  protocol.stack: [pure_sh, esb, esi]
  behavior.schedule.0.controller: [C1, A1, D1]
  protocol.rules: [ours, authors]
seeds: 10
metrics: [t_gt_s, sync.concluded, sync.delta_s, sync.delta_censored, messages.sent]
