# expect: random placement needs at most 50%
robots: {count: 200, placement: {kind: random}}
