# Beyond the paper: ESB and ESI as the radio loses 0-30% of copies (Bernoulli), dispersal, oracle.
name: beyond-loss
scenario: ../examples/dispersal-d1.yaml
set:
  classifier.model: oracle
  network.radius_m: 0.8
  output.tof_stream: false
grid:
  protocol.stack: [esb, esi]
  network.loss.p: [0.0, 0.1, 0.2, 0.3]
seeds: 2
metrics: [sync.concluded, sync.delta_s, messages.sent, messages.delivery_ratio]
