# 8 robots aggregating (A1) and agreeing on it by majority vote: the worked example protocol of
# docs/tutorial.md (protocols/examples/majority.py), fed by the oracle classifier over a 0.8 m radio.
# Run it:  syncsbc run scenarios/examples/majority-vote.yaml
name: majority-vote
description: Known controller A1, 8 robots, 120 s, oracle classifier, the majority-vote example protocol, 0.8 m radius.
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
  stack: syncsbc.protocols.examples.majority:MajorityVote
  params: {period_s: 0.5, confidence: 0.5, quorum: 2}
network:
  radius_m: 0.8
