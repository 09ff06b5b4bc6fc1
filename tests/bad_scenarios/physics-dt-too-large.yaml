# expect: physics.dt_s: Input should be less than or equal to 1
physics: {dt_s: 5}
