controller:
  estop_speed: 1
  estop_speed: 2
