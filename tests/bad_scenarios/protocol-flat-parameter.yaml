# expect: protocol.tau: unknown key; stack sample_hold reads consensus, smoothing, trigger, belief (tau is belief.tau)
protocol: {stack: sample_hold, tau: 0.5}
