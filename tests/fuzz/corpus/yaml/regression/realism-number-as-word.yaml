realism:
  estimate:
    gain: fast
