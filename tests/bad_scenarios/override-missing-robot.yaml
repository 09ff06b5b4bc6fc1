# expect: robot(s) [9] do not exist (count is 8)
behavior: {overrides: [{robots: [9], halted: true}]}
