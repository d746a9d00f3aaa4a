realism:
  sensor:
    offset: {lo: 0.3, hi: 0.9}
