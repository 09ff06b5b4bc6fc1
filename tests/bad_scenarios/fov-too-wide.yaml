# expect: sensor.fov_deg: Input should be less than 180
sensor: {fov_deg: 270}
