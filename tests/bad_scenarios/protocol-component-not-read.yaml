# expect: protocol.ibs: not read by stack esb; it reads consensus, smoothing, trigger, belief, gossip, anomaly
protocol:
  stack: esb
  ibs: {quiet_s: 1.0}
