# ESB against ESI as the radio loses more copies: sync delay and message cost (oracle classifier).
# Run it:  syncsbc sweep scenarios/sweeps/loss-esb-esi.yaml --workers 2   (or --dask local)
name: loss-esb-esi
scenario: ../examples/dispersal-d1.yaml
set:
  classifier.model: oracle
  duration_s: 120          # with the oracle's 600-sample window, beliefs form after about 50 s
grid:
  protocol.stack: [esb, esi]
  network.loss.p: [0.0, 0.1, 0.3]
seeds: 2
metrics: [t_gt_s, sync.concluded, sync.delta_s, sync.delta_censored, messages.sent, messages.delivery_ratio]
