recognizer:
  [a, b]: 1
