# expect: metrics.bands: no shipped bands named 'robots-7'
metrics: {bands: "builtin:robots-7"}
