recognizer:
  a: [1, 2]
