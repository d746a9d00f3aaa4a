controller:
  kp_position: {a: 1}
