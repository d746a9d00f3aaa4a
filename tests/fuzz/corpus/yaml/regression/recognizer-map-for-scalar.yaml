recognizer:
  a: {x: 1}
