recognizer:
  locked: 3
