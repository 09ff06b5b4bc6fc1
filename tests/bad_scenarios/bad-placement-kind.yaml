# expect: robots.placement: Input tag 'hexagonal' found using 'kind' does not match
robots: {placement: {kind: hexagonal}}
