# Paper experiment: anomaly scenario 1, one halted robot (3) among dispersing robots. The per-robot
# anomaly likelihood over time comes from each run's beliefs.csv, so reproduce keeps the run directories.
name: anomaly-halted
scenario: base/anomaly-halted.yaml
grid:
  protocol.stack: [esb, esi]
seeds: 1
metrics: [sync.concluded, sync.delta_s, messages.sent]
