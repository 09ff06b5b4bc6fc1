# expect: behavior.schedule.0.controller: unknown controller id
behavior: {schedule: [{controller: Z9}]}
