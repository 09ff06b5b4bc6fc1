# The nine known controllers x 3 seeds, physics only: when does each reach ground-truth convergence?
# Run it:  syncsbc sweep scenarios/sweeps/controllers.yaml --workers 2
name: controllers
scenario: ../examples/aggregation-a1.yaml
set:
  duration_s: 60
grid:
  behavior.schedule.0.controller: [A1, A2, A3, C1, C2, C3, D1, D2, D3]
seeds: 3
metrics: [behavior, t_gt_s, real_time_factor]
