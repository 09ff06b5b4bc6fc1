# expect: robots.cont: unknown key
robots: {cont: 8}
