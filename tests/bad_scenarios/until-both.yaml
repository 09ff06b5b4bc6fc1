# expect: give exactly one of time_s or on_sync
behavior: {schedule: [{controller: A1, until: {time_s: 5, on_sync: own}}, {controller: D1}]}
