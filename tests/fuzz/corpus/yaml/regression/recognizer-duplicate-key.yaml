recognizer:
  a: 0.9
  a: 0.8
