recognizer:
  locked:
    locked: {a: 1}
