recognizer:
  c1: [[1, 2], 3]
