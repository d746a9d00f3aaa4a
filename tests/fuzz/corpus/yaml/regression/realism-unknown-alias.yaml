realism:
  sensor:
    offset: *nothere
