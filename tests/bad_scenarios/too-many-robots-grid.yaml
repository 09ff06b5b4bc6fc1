# expect: robots.placement: a grid of 40 robots
robots: {count: 40}
