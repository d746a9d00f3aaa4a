recognizer:
  - a
  - b
