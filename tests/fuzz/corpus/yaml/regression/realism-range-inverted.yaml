realism:
  sensor:
    offset: [0.9, 0.3]
