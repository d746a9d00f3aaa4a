recognizer:
  ? [a]
  : 1
