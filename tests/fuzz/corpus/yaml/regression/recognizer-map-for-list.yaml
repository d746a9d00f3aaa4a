recognizer:
  c1: {a: 1}
