realism:
  [a, b]: 1
