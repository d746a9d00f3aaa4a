realism:
  sensor:
    offset: [0.3, 0.6, 0.9]
