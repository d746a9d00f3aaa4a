realism:
  sensor: 0.5
