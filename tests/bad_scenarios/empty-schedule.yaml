# expect: behavior.schedule: List should have at least 1 item
behavior: {schedule: []}
