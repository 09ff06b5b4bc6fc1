# Beyond the paper: ESB and ESI through a partition, a one-way cut, a crash and a blackout
# (scenarios/examples/partition.yaml), cyclic pursuit, oracle.
name: beyond-partition
scenario: ../examples/partition.yaml
set:
  classifier.model: oracle
  output.tof_stream: false
grid:
  protocol.stack: [esb, esi]
seeds: 2
metrics: [sync.concluded, sync.delta_s, messages.sent, messages.delivery_ratio]
