controller:
  [kp_position]: 1
