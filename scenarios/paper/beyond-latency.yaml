# Beyond the paper: ESB and ESI as the mean radio latency grows 0-200 ms (0: no delay; else exponential
# with that mean and no floor), dispersal, oracle.
name: beyond-latency
scenario: ../examples/dispersal-d1.yaml
set:
  classifier.model: oracle
  network.radius_m: 0.8
  output.tof_stream: false
grid:
  protocol.stack: [esb, esi]
  network.latency:
    - {model: constant, delay_s: 0.0}
    - {model: exponential, min_s: 0.0, mean_s: 0.05}
    - {model: exponential, min_s: 0.0, mean_s: 0.1}
    - {model: exponential, min_s: 0.0, mean_s: 0.2}
seeds: 2
metrics: [sync.concluded, sync.delta_s, messages.sent, messages.latency_s.mean]
