# expect: robots.count: Input should be a valid integer
robots: {count: eight}
