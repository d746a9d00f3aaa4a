realism:
  sensor:
    drift: .nan
