# expect: robots 0 and 1 overlap
robots:
  count: 2
  placement: {kind: explicit, poses: [{x_m: 0.5, y_m: 0.5}, {x_m: 0.55, y_m: 0.5}]}
