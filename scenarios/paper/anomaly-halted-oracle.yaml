# Diagnostic for anomaly scenario 1: anomaly-halted.yaml with the oracle classifier. The oracle
# predicts each robot's own controller's behavior once the swarm has converged; the halted robot has
# none, so its predictions are flat Dirichlet draws: what a classifier that does not recognise a
# motionless robot's ToF history would give. The protocol side of anomaly detection is then on trial
# alone.
name: anomaly-halted-oracle
scenario: base/anomaly-halted.yaml
set:
  classifier.model: oracle
grid:
  protocol.stack: [esb, esi]
seeds: 1
metrics: [sync.concluded, sync.delta_s, messages.sent]
