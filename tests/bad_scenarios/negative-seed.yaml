# expect: seed: Input should be greater than or equal to 0
seed: -1
