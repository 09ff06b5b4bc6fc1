# expect: sensor.rate_hz: Input should be greater than 0
sensor: {rate_hz: -22}
