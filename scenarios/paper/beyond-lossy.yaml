# Beyond the paper: Delta and messages of ESB and ESI under 10% loss and 100 ms mean latency, per behavior.
name: beyond-lossy
scenario: ../examples/aggregation-a1.yaml
set:
  classifier.model: oracle
  network.radius_m: 0.8
  network.loss: {model: bernoulli, p: 0.1}
  network.latency: {model: exponential, min_s: 0.0, mean_s: 0.1}
  output.tof_stream: false
grid:
  protocol.stack: [esb, esi]
  behavior.schedule.0.controller: [C1, A1, D1]
seeds: 2
metrics: [sync.concluded, sync.delta_s, messages.sent, messages.delivery_ratio]
