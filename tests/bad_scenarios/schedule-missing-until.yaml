# expect: behavior: schedule step 0 needs 'until'
behavior: {schedule: [{controller: A1}, {controller: D1}]}
