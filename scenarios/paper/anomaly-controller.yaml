# Paper experiment: anomaly scenario 2, two robots (0 and 5) on the aggregation controller among robots
# in cyclic pursuit. Per-robot anomaly likelihood from each run's beliefs.csv.
name: anomaly-controller
scenario: base/anomaly-controller.yaml
grid:
  protocol.stack: [esb, esi]
seeds: 1
metrics: [sync.concluded, sync.delta_s, messages.sent]
