# 8 robots aggregating (A1) and agreeing on it with ESB's Boolean gossip over entropy-fusion Stage 1:
# the worked composition of docs/protocols.md, "Extension points" (protocols/examples/esb_entropy.py),
# fed by the oracle classifier over a 0.8 m radio. Compare with esb-oracle-aggregation.yaml.
# Run it:  syncsbc run scenarios/examples/esb-entropy.yaml
name: esb-entropy
description: Known controller A1, 8 robots, 120 s, oracle classifier, ESB gossip over entropy fusion, 0.8 m radius.
seed: 0
duration_s: 120
robots:
  count: 8
  placement: {kind: grid, dx_m: 0.38, dy_m: 0.7}
behavior:
  schedule:
    - controller: A1
classifier:
  model: oracle
  oracle: {accuracy: 0.95, spread: 0.3}
protocol:
  stack: syncsbc.protocols.examples.esb_entropy:EntropyESB
  params: {belief: {on: 0.3, off: 0.15}}
network:
  radius_m: 0.8
