realism:
  sensor: {offest: 0.5}
