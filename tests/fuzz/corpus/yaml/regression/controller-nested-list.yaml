controller:
  kp_position: [[1], [2]]
