controller:
  estop_speed: {v: 1}
