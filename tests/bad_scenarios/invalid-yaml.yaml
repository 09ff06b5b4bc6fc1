# expect: invalid YAML
robots: {count: 8
duration_s: 3
