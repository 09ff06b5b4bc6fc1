# expect: sensor.dropout_p: Input should be less than or equal to 1
sensor: {dropout_p: 1.5}
