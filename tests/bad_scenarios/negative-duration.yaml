# expect: duration_s: Input should be greater than 0
duration_s: -5
