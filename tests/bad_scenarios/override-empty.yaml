# expect: an override needs halted: true or a controller
behavior: {overrides: [{robots: [1]}]}
