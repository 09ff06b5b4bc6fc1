# expect: robotz: unknown key
robotz: {count: 8}
