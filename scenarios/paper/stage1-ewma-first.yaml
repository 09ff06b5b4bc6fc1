# Diagnostic for the Stage-1 claim: stage1.yaml with one change, the EWMA P starts at the first
# prediction (protocol.smoothing.init: first) instead of at zero (the authors' choice). With P at zero the
# thresholds on P's magnitude (Sample-and-Hold's tau, Averaging's belief.on) wait out the ramp of alpha
# from 0.05, while entropy fusion normalises P and does not; started at the first prediction, every
# strategy faces the same P.
name: stage1-ewma-first
scenario: ../examples/aggregation-a1.yaml
set:
  classifier.model: builtin
  network.radius_m: 0.8
  robots.placement: {kind: random}
  output.tof_stream: false
  protocol.smoothing.init: first
grid:
  protocol.stack: [sample_hold, averaging, entropy, variance]
  behavior.schedule.0.controller: [C1, A1, D1]
seeds: 3
metrics: [t_gt_s, sync.swarm_formation_delay_s, sync.false_positives, sync.concluded]
