realism:
  sensor: {drift: 0.01}
  sensor: {drift: 0.02}
