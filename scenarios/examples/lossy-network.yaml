# 8 HeRo+ robots dispersing (D1) over a poor radio: bursty loss, heavy-tailed latency, a finite bitrate
# with collisions, occasional duplicates, and range judged both at send and at delivery time.
# Run it:  syncsbc run scenarios/examples/lossy-network.yaml
name: lossy-network
description: Known controller D1, 8 robots, 120 s, over a lossy, slow and crowded radio.
seed: 0
duration_s: 120
arena:
  width_m: 1.71
  height_m: 1.42
robots:
  count: 8
  placement:
    kind: grid
    dx_m: 0.38
    dy_m: 0.7
behavior:
  schedule:
    - controller: D1
network:
  radius_m: 0.8
  range_check: both
  latency:
    model: lognormal        # 2 ms floor, 50 ms mean, long tail
    min_s: 0.002
    mean_s: 0.05
    sigma: 0.9
    per: copy
  ordering: none            # copies may overtake each other
  duplicate_p: 0.02
  loss:
    model: gilbert_elliott  # bursts: bad spells last 4 copies on average; about 17% lost overall
    p_good_to_bad: 0.05
    p_bad_to_good: 0.25
    loss_good: 0.02
    loss_bad: 0.9
  capacity:
    bitrate_bps: 20000      # a 20 kbit/s radio
    queue_limit: 4
    collisions: true
