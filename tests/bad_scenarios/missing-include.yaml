# expect: nothere.yaml: file not found
include: nothere.yaml
