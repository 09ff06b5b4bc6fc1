# expect: is not inside the
robots:
  count: 1
  placement: {kind: explicit, poses: [{x_m: 3.0, y_m: 0.5}]}
