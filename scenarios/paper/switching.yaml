# Paper experiment: behavior switching C1 -> A1 -> D1, Delta per switch for PureSH, ESB and ESI, under
# both rule sets (ours, the authors'), 10 seeds.
# Run it:  syncsbc sweep scenarios/paper/switching.yaml --workers 2   (or: syncsbc reproduce switching)
name: switching
scenario: base/switching.yaml
grid:
  protocol.stack: [pure_sh, esb, esi]
  protocol.rules: [ours, authors]
seeds: 10
metrics: [segments.1.start_s, segments.2.start_s, sync.segments.0.delta_s, sync.segments.1.delta_s, messages.sent]
