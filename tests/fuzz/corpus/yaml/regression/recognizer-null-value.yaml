recognizer:
  a:
