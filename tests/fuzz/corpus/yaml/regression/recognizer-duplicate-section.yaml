recognizer:
  a: 0.9
recognizer:
  a: 0.8
