# expect: explicit placement lists 1 poses for 2 robots
robots:
  count: 2
  placement: {kind: explicit, poses: [{x_m: 0.5, y_m: 0.5}]}
